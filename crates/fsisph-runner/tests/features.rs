//! The cargo features that compile physics in (docs/architecture.md, "Cargo features").
//! With the default features every test here but the first is compiled out; run them with
//! `cargo test -p fsisph-runner --no-default-features --test features`: a scene that needs
//! what the build left out is rejected before its first step, with the reason.

mod common;

#[allow(unused_imports)]
use sph_io::scene::SceneSource;
#[allow(unused_imports)]
use std::path::PathBuf;

#[test]
fn the_runner_forwards_its_features() {
    // fsisph-runner's features turn on the library features, and nothing else in this
    // build turns them on behind its back (the workspace declares both crates with
    // `default-features = false`).
    assert_eq!(fsisph_hydro::STRENGTH_CODE, cfg!(feature = "strength"));
    assert_eq!(sph_integrators::STRENGTH, cfg!(feature = "strength"));
    assert_eq!(fsisph_hydro::INTERFACE_CODE, cfg!(feature = "interface"));
    assert_eq!(sph_integrators::BODY_FORCES, cfg!(feature = "body-forces"));
}

#[allow(dead_code)]
fn scene(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name)
}

#[allow(dead_code)]
fn rejection(src: SceneSource, tag: &str) -> String {
    common::run_in_temp(&src, tag, |r, _| match r {
        Err(e) => e.to_string(),
        Ok(o) => panic!("{tag}: expected a rejection, got {o:?}"),
    })
}

#[cfg(not(feature = "strength"))]
#[test]
fn without_strength_a_solid_is_rejected() {
    let text = common::elastic_bar(
        "strength = { type = \"library\", material = \"granite\" }",
        "fsisph",
        1e-6,
    );
    let m = rejection(SceneSource::new("solid.toml", text, vec![]), "solid");
    assert!(
        m.contains("rock") && m.contains("strength") && m.contains("feature"),
        "{m}"
    );
}

#[cfg(not(feature = "interface"))]
#[test]
fn without_interface_fsisph_rejects_a_second_material() {
    let src = SceneSource::read(
        scene("kh-mcnally.toml"),
        vec!["setup.n=16".into(), "scene.formulation=\"fsisph\"".into()],
    )
    .unwrap();
    let m = rejection(src, "two");
    assert!(m.contains("interface") && m.contains("feature"), "{m}");
    // Classic SPH has no interface code to leave out: it still runs two materials.
    let src = SceneSource::read(
        scene("kh-mcnally.toml"),
        vec![
            "setup.n=16".into(),
            "scene.formulation=\"sph\"".into(),
            "scene.end_time=0.01".into(),
        ],
    )
    .unwrap();
    common::run_in_temp(&src, "features-sph", |r, _| {
        r.as_ref().expect("SPH runs two materials");
    });
}

#[cfg(not(feature = "body-forces"))]
#[test]
fn without_body_forces_gravity_is_rejected_naming_the_key() {
    let src = SceneSource::read(
        scene("rayleigh-taylor.toml"),
        vec![
            "setup.nx=8".into(),
            "setup.ny=16".into(),
            "scene.formulation=\"sph\"".into(),
        ],
    )
    .unwrap();
    let m = rejection(src, "gravity");
    assert!(m.contains("setup") && m.contains("body-forces"), "{m}");
}

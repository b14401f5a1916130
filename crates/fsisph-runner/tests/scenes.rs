//! The shipped scenes parse, validate and build; bad input gives one-line errors.

use fsisph_runner::{RunError, RunOptions, build_materials, build_particles, list_scenes, run};
use sph_io::scene::SceneSource;
use std::path::PathBuf;

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn scene(name: &str) -> PathBuf {
    scenes_dir().join(name)
}

#[test]
fn every_shipped_scene_parses_validates_and_builds() {
    let entries = list_scenes(&scenes_dir()).unwrap();
    let names: Vec<_> = entries.iter().map(|e| e.name.as_str()).collect();
    for want in [
        "sod",
        "noh-planar",
        "sedov-2d",
        "sedov-3d",
        "water-air-tube",
        "kh-mcnally",
        "kh-sharp",
        "rayleigh-taylor",
        "blob",
        "blob-half",
        "shock-water-column",
        "shock-water-column-quick",
    ] {
        assert!(names.contains(&want), "{names:?}");
    }
    for e in &entries {
        assert!(
            !e.description.is_empty(),
            "{} has no description",
            e.path.display()
        );
        let src = SceneSource::read(&e.path, vec![]).unwrap();
        let s = src.parse().unwrap_or_else(|err| panic!("{err}"));
        let m = build_materials(&s, &src.file).unwrap();
        // Total mass: each region tiles its box, so Σm = Σ ρ V exactly up to round-off.
        let (count, mass, energy) = match s.scene.dim {
            1 => summarise(&build_particles::<1>(&s, &m, &src.file).unwrap()),
            2 => summarise(&build_particles::<2>(&s, &m, &src.file).unwrap()),
            _ => summarise(&build_particles::<3>(&s, &m, &src.file).unwrap()),
        };
        if s.setup.is_some() {
            // Built-in problems: their masses are checked by sph-problems' set-up tests; here
            // the scene builds with finite, positive mass and energy.
            assert!(count > 0 && mass > 0.0 && mass.is_finite() && energy.is_finite());
            if s.scene.name.starts_with("kh-") {
                // Both KH variants carry ∫ρ dA = 1.5 on the unit box (midpoint rule: the
                // smooth ramps are resolved to ~1e-4 at 128²; the sharp band exactly).
                assert!((mass - 1.5).abs() < 2e-4, "{}: {mass}", s.scene.name);
            }
            continue;
        }
        let expect_mass: f64 = s
            .regions
            .iter()
            .map(|r| {
                let (lo, hi) = r.shape.bounds();
                r.rho * lo.iter().zip(&hi).map(|(a, b)| b - a).product::<f64>()
            })
            .sum();
        // 1e-12: a sum of ≤ 33k equal terms loses at most ~N·ε relative.
        assert!(
            (mass - expect_mass).abs() < 1e-12 * expect_mass,
            "{}: mass {mass} vs {expect_mass}",
            s.scene.name
        );
        let expected_count = match s.scene.name.as_str() {
            "sod" => 450,
            "noh-planar" => 100,
            "sedov-2d" => 128 * 128,
            "sedov-3d" => 32 * 32 * 32,
            "water-air-tube" => 1060,
            _ => count,
        };
        assert_eq!(count, expected_count, "{}", s.scene.name);
        if s.scene.name.starts_with("sedov") {
            // The source deposits E = 1 on top of the ambient u = P0/((γ−1)ρ0) = 1.5e-6.
            let ambient = 1.5e-6 * expect_mass;
            // 1e-11: a naive sum of 32768 terms carries ~N·ε ≈ 4e-12 of round-off.
            assert!(
                (energy - ambient - 1.0).abs() < 1e-11,
                "{}: E = {energy}",
                s.scene.name
            );
        }
    }
}

fn summarise<const D: usize>(p: &sph_core::Particles<D>) -> (usize, f64, f64) {
    let mass: f64 = p.mass().iter().sum();
    let energy: f64 = p.mass().iter().zip(p.u()).map(|(m, u)| m * u).sum();
    (p.len(), mass, energy)
}

fn run_err(sets: &[&str]) -> RunError {
    let src = SceneSource::read(
        scene("sod.toml"),
        sets.iter().map(|s| s.to_string()).collect(),
    )
    .unwrap();
    let out = std::env::temp_dir().join(format!("fsisph-runner-bad-{}", std::process::id()));
    let r = run(
        &src,
        RunOptions {
            out_dir: Some(out),
            threads: Some(1),
            ..Default::default()
        },
    );
    match r {
        Err(e) => e,
        Ok(o) => panic!("expected an error, got {o:?}"),
    }
}

fn text_err(edit: impl Fn(&str) -> String) -> String {
    let text = std::fs::read_to_string(scene("sod.toml")).unwrap();
    let e = SceneSource::new("sod.toml", edit(&text), vec![])
        .parse()
        .unwrap_err();
    let m = e.to_string();
    assert!(!m.contains('\n'), "not one line: {m}");
    m
}

#[test]
fn malformed_toml_names_file_and_line() {
    let m = text_err(|t| t.replace("end_time = 0.2", "end_time = 0.2.3"));
    let text = std::fs::read_to_string(scene("sod.toml")).unwrap();
    let line = text
        .lines()
        .position(|l| l.starts_with("end_time"))
        .unwrap()
        + 1;
    assert!(
        m.starts_with(&format!("sod.toml:{line}: `scene.end_time`")),
        "{m}"
    );
}

#[test]
fn unknown_key_lists_the_allowed_keys() {
    let m = text_err(|t| t.replace("cfl = 0.25", "cfll = 0.25"));
    assert!(
        m.contains("`integrator.cfll`") && m.contains("unknown field") && m.contains("`cfl`"),
        "{m}"
    );
}

#[test]
fn negative_density_names_key_and_range() {
    let e = run_err(&["regions.1.rho=-0.125"]);
    assert!(e.is_input_error());
    let m = e.to_string();
    assert!(
        m.contains("`regions.1.rho` = -0.125 is outside the allowed range (0, inf)"),
        "{m}"
    );
}

#[test]
fn empty_regions_are_reported() {
    // A box of zero width.
    let m = run_err(&["regions.1.shape.lo=[1.0]"]).to_string();
    assert!(
        m.contains("regions.1.shape.hi.0") && m.contains("empty"),
        "{m}"
    );
    // A box entirely inside an earlier region: valid TOML and physics, but no particles.
    let e = run_err(&["regions.1.shape.lo=[0.1]", "regions.1.shape.hi=[0.2]"]);
    assert!(e.is_input_error());
    let m = e.to_string();
    assert!(
        m.contains("`regions.1`") && m.contains("contains no particles"),
        "{m}"
    );
}

#[test]
fn wrong_vector_length_names_dim() {
    let m = run_err(&["regions.0.velocity=[0.0, 1.0]"]).to_string();
    assert!(
        m.contains("`regions.0.velocity` has 2 components; `scene.dim` = 1 needs 1"),
        "{m}"
    );
}

#[test]
fn unknown_material_lists_the_known_ones() {
    let m = run_err(&["regions.0.material=\"air\""]).to_string();
    assert!(
        m.contains("`regions.0.material` `air` is not a material of this scene (known: gas)"),
        "{m}"
    );
}

#[test]
fn unknown_formulation_lists_the_variants() {
    let m = text_err(|t| t.replace("formulation = \"sph\"", "formulation = \"crksph\""));
    assert!(
        m.contains("`scene.formulation`") && m.contains("`sph`, `psph`") && m.contains("crksph"),
        "{m}"
    );
}

#[test]
fn bad_fsisph_presets_and_options_are_named() {
    let e = run_err(&[
        "scene.formulation=\"fsisph\"",
        "fsisph.preset=\"fsisph-2030\"",
    ]);
    assert!(e.is_input_error());
    let m = e.to_string();
    assert!(
        m.contains("`fsisph.preset`") && m.contains("fsisph-2030") && m.contains("fsisph-paper"),
        "{m}"
    );
    let e = run_err(&[
        "scene.formulation=\"fsisph\"",
        "fsisph.options={ energy_partitoin = \"paper-fij\" }",
    ]);
    assert!(e.is_input_error());
    let m = e.to_string();
    assert!(
        m.contains("`fsisph.options`") && m.contains("energy_partitoin"),
        "{m}"
    );
    assert_eq!(m.lines().count(), 1, "{m}");
}

#[test]
fn several_problems_are_reported_together() {
    let m = run_err(&[
        "integrator.cfl=0",
        "materials.0.eos.gamma=1.0",
        "exact.left.rho=0",
    ])
    .to_string();
    assert!(m.contains("3 invalid values"), "{m}");
    assert!(
        m.contains("`integrator.cfl` = 0 is outside the allowed range (0, 1]"),
        "{m}"
    );
    assert!(
        m.contains("`materials.0.eos`") && m.contains("gamma"),
        "{m}"
    );
    assert!(m.contains("`exact.left.rho`"), "{m}");
}

#[test]
fn the_three_formulations_run_the_shipped_sod() {
    // One scene, three formulations (`--formulation`), each against the exact solution at
    // half the default resolution (200 + 25 particles). The gate is 1.6× the independent
    // classic SPH's L1(ρ) = 0.00682 at this resolution (validation.md §1.3), as the
    // full-resolution gate 0.0075 is 1.5× its value there.
    for (name, preset) in [
        ("sph", None),
        ("psph", None),
        ("fsisph", Some("fsisph-hllc")),
        ("fsisph", Some("fsisph-paper")),
    ] {
        let mut sets = vec![
            format!("scene.formulation=\"{name}\""),
            "regions.0.n=[200]".to_string(),
        ];
        if let Some(p) = preset {
            sets.push(format!("fsisph.preset=\"{p}\""));
        }
        let src = SceneSource::read(scene("sod.toml"), sets).unwrap();
        let out = std::env::temp_dir().join(format!(
            "fsisph-runner-3f-{name}-{}-{}",
            preset.unwrap_or(""),
            std::process::id()
        ));
        let r = run(
            &src,
            RunOptions {
                out_dir: Some(out.clone()),
                ..RunOptions::default()
            },
        )
        .unwrap_or_else(|e| panic!("{name} {preset:?}: {e}"));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let l1 = summary["extra"]["l1_rho"].as_f64().unwrap();
        eprintln!(
            "{name} {preset:?}: L1(rho) = {l1:.5}, dE/E = {}",
            summary["energy_error_relative"]
        );
        assert!(l1 < 0.011, "{name}: L1(rho) = {l1}");
        // The walls' mirror ghosts keep their share of the pair work, so energy is conserved
        // to ~1e-10 here rather than to round-off (periodic scenes: ~1e-15).
        assert!(summary["energy_error_relative"].as_f64().unwrap().abs() < 1e-8);
        let _ = r;
        let _ = std::fs::remove_dir_all(&out);
    }
}

/// The box a scene's maps are drawn in: a `[setup]`'s box with its periodic axes, or
/// `[domain]`, or none for an open domain.
#[test]
fn scene_domains_come_from_the_setup_or_the_domain() {
    let domain = |name: &str, sets: Vec<String>| {
        let src = SceneSource::read(scene(name), sets).unwrap();
        let s = src.parse().unwrap();
        fsisph_runner::scene_domain(&s, &src.file).unwrap()
    };
    let kh = domain("kh-mcnally.toml", vec!["setup.n=16".into()]).unwrap();
    assert_eq!(
        (kh.lo.clone(), kh.hi.clone()),
        (vec![0.0, 0.0], vec![1.0, 1.0])
    );
    assert_eq!(kh.periodic, vec![true, true]);
    let rt = domain("rayleigh-taylor.toml", vec![]).unwrap();
    assert_eq!(
        rt.periodic,
        vec![true, false],
        "RT: periodic in x, walls in y"
    );
    let bx = rt.periodic_box::<2>().unwrap();
    assert!(bx.any() && bx.bounds().is_some());
    assert!(rt.periodic_box::<3>().is_none(), "dimension checked");
    // Sod has a [domain] box without periodic axes; Noh has none (open).
    let sod = domain("sod.toml", vec![]).unwrap();
    assert_eq!(
        (sod.lo.clone(), sod.hi.clone(), sod.periodic.clone()),
        (vec![0.0], vec![1.0], vec![false])
    );
    assert!(domain("noh-planar.toml", vec![]).is_none());
}

#[test]
fn vtu_snapshots_read_back_and_render_with_their_scene() {
    // A 2-D periodic run whose last snapshot is at the end time: the VTU read back must hold
    // the final.csv state (both written from the same particles; CSV in shortest round-trip
    // decimal, VTU in raw f64), and render with the scene's box.
    let kh = scene("kh-sharp.toml");
    let sets = [
        "setup.n=16",
        "scene.end_time=0.02",
        "output.snapshot_every=0.01",
        "output.formats=[\"vtu\"]",
    ];
    let src = SceneSource::read(&kh, sets.iter().map(|s| s.to_string()).collect()).unwrap();
    let out = std::env::temp_dir().join(format!("fsisph-runner-vtu-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    run(
        &src,
        RunOptions {
            out_dir: Some(out.clone()),
            threads: Some(1),
            ..Default::default()
        },
    )
    .unwrap();
    let snaps = out.join("snapshots");
    let mut vtus: Vec<PathBuf> = std::fs::read_dir(&snaps)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "vtu"))
        .collect();
    vtus.sort();
    let last = vtus.last().expect("snapshots written").clone();
    let t = fsisph_runner::snapshot_time(&last).expect("listed in the .pvd");
    assert!((t - 0.02).abs() < 1e-12, "last snapshot at t = {t}");
    let v = fsisph_runner::read_state_vtu(&last).unwrap();
    let c = fsisph_runner::read_state_csv(&out.join("final.csv")).unwrap();
    assert_eq!(v.dim, 2);
    assert_eq!(v.pos, c.pos);
    for col in [
        "rho", "P", "u", "cs", "h", "mass", "id", "material", "vx", "vy",
    ] {
        assert_eq!(v.fields[col], c.fields[col], "column {col}");
    }
    let png = out.join("snap.png");
    fsisph_runner::render_file(&last, "rho", &png, Some(&kh)).unwrap();
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    // A scene of another dimension is refused, naming the file.
    let err = fsisph_runner::render_file(&last, "rho", &png, Some(&scene("sod.toml")))
        .unwrap_err()
        .to_string();
    assert!(err.contains("2-D") && err.contains("1-D"), "{err}");
    // Not a VTU: a clear error.
    let err = fsisph_runner::render_file(&out.join("summary.json"), "rho", &png, None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("summary.json"), "{err}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn inflow_and_outflow_planes_are_checked_and_named() {
    let n = std::fs::read_to_string(scene("sod.toml"))
        .unwrap()
        .matches("[[boundaries]]")
        .count();
    let m = text_err(|t| {
        format!(
            "{t}\n[[boundaries]]\ntype = \"inflow\"\naxis = 0\nposition = 0.0\nside = \"lower\"\n\
             material = \"steam\"\nrho = 1.0\nspeed = -1.0\nspacing = 0.01\n"
        )
    });
    assert!(
        m.contains(&format!("`boundaries.{n}.material`")) && m.contains("steam"),
        "{m}"
    );
    assert!(
        m.contains(&format!(
            "`boundaries.{n}.speed` = -1 is outside the allowed range (0, inf)"
        )),
        "{m}"
    );
    assert!(
        m.contains(&format!("`boundaries.{n}.pressure`")) && m.contains("exactly one"),
        "{m}"
    );
    let m = text_err(|t| {
        format!(
            "{t}\n[[boundaries]]\ntype = \"outflow\"\naxis = 0\nposition = 1.0\nside = \"upper\"\nspeed = 1.0\n"
        )
    });
    assert!(m.contains("unknown field `speed`"), "{m}");
}

/// The viscous-diffusion time-step limit (`fsisph_hydro::VISCOUS_DIFFUSION_NUMBER`) was
/// added so that strong viscosity cannot ring; it must stay inactive for every shipped scene
/// (and so leave their steps and results bitwise as they were): there K′ C_l / n_per_h must
/// be below the number, since the limit binds only above it.
#[test]
fn the_viscous_time_step_limit_is_inactive_in_every_shipped_scene() {
    use fsisph_hydro::{VISCOUS_DIFFUSION_NUMBER, viscous_stiffness};
    let mut dirs = vec![scenes_dir(), scenes_dir().join("extremes")];
    let mut checked = 0;
    while let Some(dir) = dirs.pop() {
        for e in list_scenes(&dir).unwrap() {
            let src = SceneSource::read(&e.path, vec![]).unwrap();
            let s = src.parse().unwrap_or_else(|err| panic!("{err}"));
            let q = fsisph_runner::viscosity(&s);
            let kind = s.kernel.kind;
            let k = match s.scene.dim {
                1 => viscous_stiffness::<1, _, _>(&kind, &q),
                2 => viscous_stiffness::<2, _, _>(&kind, &q),
                _ => viscous_stiffness::<3, _, _>(&kind, &q),
            };
            let ratio = k / s.kernel.n_per_h;
            assert!(
                ratio < VISCOUS_DIFFUSION_NUMBER,
                "{}: K'C_l/n_per_h = {ratio:.3}",
                e.path.display()
            );
            checked += 1;
        }
    }
    assert!(checked >= 20, "{checked}");
}

/// A negative-energy stop names where the particle is, its density and h, beside its id and
/// material, in the error and in `error.txt` (FSISPH's own-stress interface on the granite
/// against 1 Pa gas case, without step retries, stops at step 3: docs/results/extremes.md).
#[test]
fn a_negative_energy_stop_locates_the_particle() {
    let out = std::env::temp_dir().join(format!("scenes-neg-u-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let src = SceneSource::read(
        scenes_dir().join("extremes/scales.toml"),
        vec!["integrator.step_retries=0".into()],
    )
    .unwrap();
    let e = run(
        &src,
        RunOptions {
            threads: Some(1),
            out_dir: Some(out.clone()),
            ..Default::default()
        },
    )
    .unwrap_err();
    let RunError::Simulation { message, .. } = &e else {
        panic!("{e}");
    };
    assert!(
        message.contains(
            "negative specific internal energy at particle 200 (id 200, material `gas`, x = [0.50"
        ) && message.contains(", rho = 0.000943")
            && message.contains(", h = 0.0101"),
        "{message}"
    );
    let text = std::fs::read_to_string(out.join("error.txt")).unwrap();
    assert_eq!(text.trim(), message.trim());
    std::fs::remove_dir_all(&out).unwrap();
}

use super::*;

const BASE: &str = r#"
[scene]
name = "tube"
dim = 1
end_time = 0.2

[[materials]]
name = "gas"
eos = { type = "gamma-law", gamma = 1.4 }

[[regions]]
material = "gas"
shape = { type = "box", lo = [0.0], hi = [0.5] }
n = [40]
rho = 1.0
pressure = 1.0

[[regions]]
material = "gas"
shape = { type = "box", lo = [0.5], hi = [1.0] }
mass_match = true
rho = 0.125
pressure = 0.1
"#;

fn err(text: &str, sets: &[&str]) -> String {
    SceneSource::new("t.toml", text, sets.iter().map(|s| s.to_string()).collect())
        .parse()
        .unwrap_err()
        .to_string()
}

#[test]
fn base_scene_parses_with_defaults() {
    let s = SceneSource::new("t.toml", BASE, vec![]).parse().unwrap();
    assert_eq!(s.scene.formulation, FormulationName::Sph);
    assert_eq!(s.kernel.n_per_h, 4.0);
    assert_eq!(s.viscosity.kind, ViscosityKind::Limited);
    assert_eq!(s.regions.len(), 2);
    assert!(s.regions[1].mass_match);
}

#[test]
fn unknown_key_names_line_key_and_allowed_keys() {
    let text = BASE.replace("rho = 0.125", "rhoo = 0.125");
    let m = err(&text, &[]);
    let line = BASE
        .lines()
        .position(|l| l.contains("rho = 0.125"))
        .unwrap()
        + 1;
    assert!(
        m.starts_with(&format!("t.toml:{line}: `regions.1.rhoo`")),
        "{m}"
    );
    assert!(
        m.contains("unknown field") && m.contains("`pressure`"),
        "{m}"
    );
    assert!(!m.contains('\n'));
}

#[test]
fn wrong_type_inside_inline_table_names_the_nested_key() {
    let text = BASE.replace("hi = [0.5]", "hi = \"x\"");
    let m = err(&text, &[]);
    assert!(m.contains("`regions.0.shape"), "{m}");
    assert!(!m.contains('\n'));
}

#[test]
fn malformed_toml_gives_a_line() {
    let text = BASE.replace("dim = 1", "dim = = 1");
    let m = err(&text, &[]);
    assert!(m.starts_with("t.toml:4: `scene.dim`"), "{m}");
}

#[test]
fn validation_reports_every_problem() {
    let m = err(
        BASE,
        &[
            "regions.0.rho=-1",
            "integrator.cfl=1.5",
            "regions.1.material=\"air\"",
            "integrator.step_retries=51",
            "integrator.dt_check_fraction=1.5",
        ],
    );
    assert!(m.contains("5 invalid values"), "{m}");
    assert!(
        m.contains("`integrator.dt_check_fraction` = 1.5 is outside the allowed range [0, 1]"),
        "{m}"
    );
    assert!(
        m.contains("`integrator.step_retries` = 51 is outside the allowed range [0, 50]"),
        "{m}"
    );
    assert!(
        m.contains("`regions.0.rho` = -1 is outside the allowed range (0, inf)"),
        "{m}"
    );
    assert!(
        m.contains("`integrator.cfl` = 1.5 is outside the allowed range (0, 1]"),
        "{m}"
    );
    assert!(
        m.contains("`regions.1.material` `air` is not a material"),
        "{m}"
    );
}

#[test]
fn vector_length_and_gamma_are_checked() {
    let m = err(
        BASE,
        &["regions.0.velocity=[1.0, 2.0]", "materials.0.eos.gamma=0.9"],
    );
    assert!(
        m.contains("`regions.0.velocity` has 2 components; `scene.dim` = 1 needs 1"),
        "{m}"
    );
    assert!(
        m.contains("`materials.0.eos`") && m.contains("gamma"),
        "{m}"
    );
}

#[test]
fn empty_region_box_is_reported() {
    let m = err(BASE, &["regions.0.shape.hi=[0.0]"]);
    assert!(
        m.contains("regions.0.shape.hi.0") && m.contains("empty"),
        "{m}"
    );
}

#[test]
fn overrides_unknown_paths_are_errors() {
    let m = err(BASE, &["regions.7.rho=1"]);
    assert!(
        m.contains("unknown path `regions.7.rho`") && m.contains("has 2 entries"),
        "{m}"
    );
    let m = err(BASE, &["scene.dim.x=1"]);
    assert!(m.contains("`scene.dim` is a value"), "{m}");
    let m = err(BASE, &["scene.colour=1"]);
    assert!(
        m.contains("--set `scene.colour=1`") && m.contains("unknown field `colour`"),
        "{m}"
    );
    let m = err(BASE, &["noequals"]);
    assert!(m.contains("expected `key=value`"), "{m}");
}

#[test]
fn unknown_formulation_lists_the_variants() {
    let text = BASE.replace("end_time = 0.2", "end_time = 0.2\nformulation = \"crk\"");
    let m = err(&text, &[]);
    assert!(
        m.contains("`scene.formulation`") && m.contains("`psph`"),
        "{m}"
    );
}

#[test]
fn override_values_are_toml_values_or_strings() {
    let s = SceneSource::new(
        "t.toml",
        BASE,
        vec![
            "scene.formulation=psph".into(),
            "sph.xsph=0.5".into(),
            "regions.0.n=[80]".into(),
        ],
    )
    .parse()
    .unwrap();
    assert_eq!(s.scene.formulation, FormulationName::Psph);
    assert_eq!(s.sph.xsph, 0.5);
    assert_eq!(s.regions[0].n, Some(vec![80]));
}

#[test]
fn locate_finds_headers_and_array_indices() {
    let text = "[a]\nx = 1\n[[r]]\ny = 2\n[[r]]\nz = { w = 3 }\n";
    let z = text.find("w = 3").unwrap() + 4;
    assert_eq!(locate(text, z, z + 1), (6, "r.1.z.w".to_string()));
    let x = text.find("x =").unwrap();
    assert_eq!(locate(text, x, x + 1), (2, "a.x".to_string()));
}

mod props {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// An override `regions.i.rho=v` reaches exactly region i with exactly the bits of v
        /// (TOML float syntax from Rust's shortest round-trip `{:?}`), and nothing else.
        #[test]
        fn override_round_trips_bitwise(i in 0usize..2, v in prop::num::f64::NORMAL) {
            let set = format!("regions.{i}.rho={v:?}");
            let s = SceneSource::new("t.toml", BASE, vec![set]).parse_unvalidated().unwrap();
            prop_assert_eq!(s.regions[i].rho.to_bits(), v.to_bits());
            let other = if i == 0 { 0.125 } else { 1.0 };
            prop_assert_eq!(s.regions[1 - i].rho, other);
        }

        /// Any index past the end is an error naming the path, never a panic.
        #[test]
        fn out_of_range_index_is_an_error(i in 2usize..1000) {
            let set = format!("regions.{i}.rho=1.0");
            let e = SceneSource::new("t.toml", BASE, vec![set]).parse().unwrap_err().to_string();
            let expected = format!("unknown path `regions.{i}.rho`");
            prop_assert!(e.contains(&expected), "{}", e);
        }
    }
}

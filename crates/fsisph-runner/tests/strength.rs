//! Solids in scene files: `[[materials]] strength = { ... }` gives the material deviatoric
//! stress (FSISPH), checked against the exact elastic standing wave; SPH/PSPH and bad
//! parameters are rejected with the key named.

mod common;

use common::{A, RHO};
use fsisph_runner::read_state_csv;
use sph_io::scene::SceneSource;
use std::f64::consts::{PI, TAU};

// A periodic 1-D bar of a stiffened-gas "rock" (γ = 2, P0 = 1e9 Pa, ρ = 1000 kg/m³, so the
// bulk modulus is K = ρc² = γ(P + P0) ≈ 2e9 Pa) with a small square-wave velocity ±A,
// A = 0.1 m/s (1e-4 of the sound speed: linear acoustics).
const K: f64 = 2.0 * (1e9 + 1e5);
const MU: f64 = 1.5e9;

/// Projection of the velocity on the fundamental mode sin(2πx) of the periodic bar.
fn fundamental(x: &[f64], v: &[f64]) -> f64 {
    x.iter()
        .zip(v)
        .map(|(x, v)| v * (TAU * x).sin())
        .sum::<f64>()
        * 2.0
        / x.len() as f64
}

fn run_bar(strength: &str, end_time: f64, tag: &str) -> (f64, f64) {
    let src = SceneSource::new(
        "elastic-bar.toml",
        common::elastic_bar(strength, "fsisph", end_time),
        vec![],
    );
    common::run_in_temp(&src, &format!("strength-{tag}"), |r, out| {
        if let Err(e) = r {
            panic!("{tag}: {e}");
        }
        let state = read_state_csv(&out.join("final.csv")).unwrap();
        let x: Vec<f64> = state.pos.iter().map(|p| p[0]).collect();
        let a = fundamental(&x, &state.fields["vx"]);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        (a, summary["energy_error_relative"].as_f64().unwrap())
    })
}

#[test]
fn an_elastic_bar_rings_at_the_longitudinal_wave_speed() {
    // Linear elasticity under uniaxial strain: the fundamental mode of the velocity rings as
    // a0 cos(ωt) with ω = 2π c/L, c = √((K + 4μ/3)/ρ) for a solid and √(K/ρ) for a fluid
    // (each mode of the square wave evolves on its own). At a quarter of the solid's period
    // the solid's mode is at its node (exactly 0) and the fluid's is at
    // cos(π/2 · c_fluid/c_solid) = 0.444. Tolerance 0.02 of a0, i.e. a 1.3 % error in the wave
    // speed (dispersion at 200 particles per wavelength and the viscosity at the velocity
    // jumps are far below that), while the fluid-vs-solid difference is 0.44.
    let c_solid = ((K + 4.0 * MU / 3.0) / RHO).sqrt();
    let c_fluid = (K / RHO).sqrt();
    let quarter = 0.25 / c_solid;
    let a0 = 4.0 * A / PI;
    let solid = format!(
        "strength = {{ type = \"elastic-plastic\", shear_modulus = {MU:e}, yield_strength = 1e12 }}"
    );
    let (a_solid, de_solid) = run_bar(&solid, quarter, "solid");
    let (a_fluid, de_fluid) = run_bar("strength = { type = \"none\" }", quarter, "fluid");
    let want_fluid = (0.5 * PI * c_fluid / c_solid).cos();
    eprintln!(
        "a/a0: solid {:.4} (exact 0), fluid {:.4} (exact {want_fluid:.4}); dE/E {de_solid:.1e}, {de_fluid:.1e}",
        a_solid / a0,
        a_fluid / a0
    );
    assert!((a_solid / a0).abs() < 0.02, "solid a/a0 = {}", a_solid / a0);
    assert!(
        (a_fluid / a0 - want_fluid).abs() < 0.02,
        "fluid a/a0 = {}",
        a_fluid / a0
    );
    // Compatible energy with the stress work in the pair terms: round-off.
    assert!(de_solid.abs() < 1e-12, "solid dE/E = {de_solid}");
}

fn parse_err(text: String) -> String {
    let e = SceneSource::new("bar.toml", text, vec![])
        .parse()
        .unwrap_err();
    let m = e.to_string();
    assert!(!m.contains('\n'), "not one line: {m}");
    m
}

#[test]
fn solids_need_fsisph_and_valid_constants() {
    let solid = "strength = { type = \"library\", material = \"granite\" }";
    for f in ["sph", "psph"] {
        let m = parse_err(common::elastic_bar(solid, f, 1e-5));
        assert!(
            m.contains("materials.0.strength") && m.contains("fsisph"),
            "{f}: {m}"
        );
    }
    let m = parse_err(common::elastic_bar(
        "strength = { type = \"elastic-plastic\", shear_modulus = -1.0, yield_strength = 1e9 }",
        "fsisph",
        1e-5,
    ));
    assert!(m.contains("materials.0.strength"), "{m}");
    let m = parse_err(common::elastic_bar(
        "strength = { type = \"library\", material = \"cheese\" }",
        "fsisph",
        1e-5,
    ));
    assert!(
        m.contains("materials.0.strength") && m.contains("granite"),
        "{m}"
    );
    let m = parse_err(common::elastic_bar(
        "strength = { type = \"elastic-plastic\", shear_modulus = 1e9 }",
        "fsisph",
        1e-5,
    ));
    assert!(m.contains("yield_strength"), "{m}");
    // A fluid (`none`) is fine for every formulation.
    for f in ["sph", "psph", "fsisph"] {
        SceneSource::new(
            "bar.toml",
            common::elastic_bar("strength = { type = \"none\" }", f, 1e-5),
            vec![],
        )
        .parse()
        .unwrap_or_else(|e| panic!("{f}: {e}"));
    }
}

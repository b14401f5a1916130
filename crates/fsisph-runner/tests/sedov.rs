//! Sedov–Taylor blasts through the shipped scenes against the exact shock radius
//! (validation.md §2.3). The full-resolution runs are ignored by default (minutes in a debug
//! build); run them with
//! `cargo test --release -p fsisph-runner --test sedov -- --ignored`.

use fsisph_runner::{RunOptions, RunOutcome, read_state_csv};
use sph_analysis::{Geometry, SedovSolution, peak, radial_bins};
use sph_core::{Dim, Dimension, Vector};
use sph_io::scene::SceneSource;
use std::path::PathBuf;

struct Blast {
    r_peak: f64,
    rho_peak: f64,
    r_exact: f64,
    energy_error: f64,
}

fn blast<const D: usize>(file: &str, sets: &[&str], n: usize) -> Blast
where
    Dim<D>: Dimension<D>,
{
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(file);
    let mut all: Vec<String> = vec!["output.formats=[]".into(), "output.png=false".into()];
    all.extend(sets.iter().map(|s| s.to_string()));
    let src = SceneSource::read(path, all).unwrap();
    let scene = src.parse().unwrap();
    let out = std::env::temp_dir().join(format!("fsisph-sedov-{D}-{n}-{}", std::process::id()));
    let opts = RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    };
    let RunOutcome::Finished(rep) = fsisph_runner::run(&src, opts).unwrap() else {
        panic!("stopped")
    };
    let state = read_state_csv(&out.join("final.csv")).unwrap();
    let pos: Vec<Vector<D>> = state
        .pos
        .iter()
        .map(|p| Vector::<D>::from_column_slice(p))
        .collect();
    // Bins one lattice spacing wide (≤ h, validation.md §2.3).
    let dx = 1.0 / n as f64;
    let bins = radial_bins(
        &pos,
        &state.fields["rho"],
        &Vector::<D>::zeros(),
        0.5,
        (0.5 / dx) as usize,
    )
    .unwrap();
    let (r, rho): (Vec<f64>, Vec<f64>) = bins
        .iter()
        .filter_map(|b| Some((b.r_mean?, b.mean?)))
        .unzip();
    let (r_peak, rho_peak) = peak(&r, &rho).unwrap();
    let geometry = if D == 2 {
        Geometry::Cylindrical
    } else {
        Geometry::Spherical
    };
    let exact = SedovSolution::new(geometry, 5.0 / 3.0, 1.0, 1.0).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    Blast {
        r_peak,
        rho_peak,
        r_exact: exact.shock_radius(scene.scene.end_time).unwrap(),
        energy_error: rep.summary.energy_error_relative,
    }
}

#[test]
fn sedov_2d_coarse_shock_radius_and_energy() {
    // 32² (h = 4 Δx = 0.125, a third of R_s): the smeared shell peaks slightly inside the
    // true shock (measured 1.4 % low); 5 % of R_s leaves room for that resolution bias
    // while still failing a blast with the wrong energy (R_s ∝ E^(1/4): ±20 % in E is ±5 %).
    let b = blast::<2>("sedov-2d.toml", &["regions.0.n=[32,32]"], 32);
    eprintln!(
        "2-D 32²: R_peak {:.4} vs {:.4}, rho_peak {:.3}, dE/E {:.2e}",
        b.r_peak, b.r_exact, b.rho_peak, b.energy_error
    );
    assert!(
        (b.r_peak / b.r_exact - 1.0).abs() < 0.05,
        "R_peak {} vs {}",
        b.r_peak,
        b.r_exact
    );
    assert!(
        b.rho_peak > 1.2 && b.rho_peak <= 4.2,
        "rho_peak {}",
        b.rho_peak
    );
    // Compatible energy: round-off only (validation.md §2.3 gate 1e-10).
    assert!(b.energy_error.abs() < 1e-10, "{}", b.energy_error);
}

#[test]
#[ignore = "full 128² resolution: ~1 min in release, far longer in a debug build"]
fn sedov_2d_full_resolution_meets_the_gates() {
    let b = blast::<2>("sedov-2d.toml", &[], 128);
    eprintln!(
        "2-D 128²: R_peak {:.4} vs {:.4}, rho_peak {:.3}, dE/E {:.2e}",
        b.r_peak, b.r_exact, b.rho_peak, b.energy_error
    );
    // validation.md §2.3: within 3 % of R_s, 1.8 ≤ ρ_peak ≤ 4.2, |ΔE/E| < 1e-10.
    assert!((b.r_peak / b.r_exact - 1.0).abs() < 0.03);
    assert!((1.8..=4.2).contains(&b.rho_peak));
    assert!(b.energy_error.abs() < 1e-10);
}

#[test]
#[ignore = "full 32³ resolution: minutes in release"]
fn sedov_3d_full_resolution_meets_the_gates() {
    let b = blast::<3>("sedov-3d.toml", &[], 32);
    eprintln!(
        "3-D 32³: R_peak {:.4} vs {:.4}, rho_peak {:.3}, dE/E {:.2e}",
        b.r_peak, b.r_exact, b.rho_peak, b.energy_error
    );
    // validation.md §2.3: within 5 % of R_s at 32³, 1.8 ≤ ρ_peak ≤ 4.2, |ΔE/E| < 1e-10.
    assert!((b.r_peak / b.r_exact - 1.0).abs() < 0.05);
    assert!((1.8..=4.2).contains(&b.rho_peak));
    assert!(b.energy_error.abs() < 1e-10);
}

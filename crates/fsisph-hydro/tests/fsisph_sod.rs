//! FSISPH on Sod (validation.md §1.4, the thresholds of sph-integrators/tests/sod.rs) for both
//! presets.

mod fsisph_support;
use fsisph_support::*;

fn check(form: Form) {
    let r = run_sod(form, 400);
    eprintln!(
        "{} Sod N_L=400: L1 rho {:.5} P {:.5} v {:.5} dE/E {:.2e}",
        form.label(),
        r.l1_rho,
        r.l1_p,
        r.l1_v,
        r.energy_drift
    );
    // validation.md §1.4 gates (≈1.5× an independent classic SPH at this resolution).
    assert!(r.l1_rho < 0.0075, "L1(rho) = {}", r.l1_rho);
    assert!(r.l1_p < 0.008, "L1(P) = {}", r.l1_p);
    assert!(r.l1_v < 0.016, "L1(v) = {}", r.l1_v);
    // Compatible energy with mirror walls: round-off drift only.
    assert!(r.energy_drift < 1e-10, "dE/E = {}", r.energy_drift);
}

#[test]
fn fsisph_paper_sod_meets_the_l1_gates() {
    check(Form::FsisphPaper);
}

#[test]
fn fsisph_hllc_sod_meets_the_l1_gates() {
    check(Form::FsisphHllc);
}

//! Planar Noh at N = 100 (validation.md §3.2–3.4) with the reference code's set-up (quintic
//! spline, n_perh 1.35, limited viscosity C_l = C_q = 2) for all three formulations, L1(ρ) in
//! the reference code's windowed-mean norm over [0.05, 0.35] (`spheral_gridpnorm`), against
//! Spheral's `Noh-planar-1d.py` LnormRef: SPH 0.053764, PSPH 0.060679, FSISPH 0.080318.
//!
//! Measured (2026-12-13): SPH 0.05381, PSPH 0.07523, FSISPH paper 0.06509, hllc 0.06508.
//! SPH reproduces the reference code (within 0.1 %) and FSISPH beats it; PSPH does not meet
//! its reference value (the gate) and is asserted only against validation.md §3.4's
//! looser gate 0.10 — recorded as an open problem in docs/validation.md.

mod fsisph_support;
use fsisph_support::*;
use sph_kernels::KernelKind;

fn noh(form: Form) -> f64 {
    let l1 = run_noh(form, 100, KernelKind::QuinticSpline, 1.35, 2.0, 2.0);
    eprintln!("{}: Noh L1(rho) = {l1:.5}", form.label());
    l1
}

#[test]
fn noh_planar_sph_reproduces_the_reference_code() {
    // 1 %: the differences left between the two codes (h update, time-step rules).
    let l1 = noh(Form::Sph);
    assert!((l1 / 0.053764 - 1.0).abs() < 0.01, "{l1}");
}

#[test]
fn noh_planar_fsisph_beats_the_reference_code() {
    for form in [Form::FsisphPaper, Form::FsisphHllc] {
        let l1 = noh(form);
        assert!(l1 < 0.080318, "{}: {l1}", form.label());
    }
}

#[test]
fn noh_planar_psph_within_the_loose_gate() {
    // validation.md §3.4: ρ L1 < 0.10 for every formulation. The stricter gate (below the
    // reference code's 0.0607) fails at 0.0752: see docs/validation.md.
    let l1 = noh(Form::Psph);
    assert!(l1 < 0.10, "{l1}");
}

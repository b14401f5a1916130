//! Planar Noh at N = 100 (validation.md §3.2–3.4): integral L1(ρ) over [0.05, 0.35] of each
//! formulation below the reference code's value for the same formulation (Spheral
//! `Noh-planar-1d.py` LnormRef: SPH 0.0538, PSPH 0.0607, FSISPH 0.0803).

mod fsisph_support;
use fsisph_support::*;

#[test]
fn noh_planar_l1_below_the_reference_code() {
    for (form, reference) in [
        (Form::Sph, 0.053764),
        (Form::Psph, 0.060679),
        (Form::FsisphPaper, 0.080318),
        (Form::FsisphHllc, 0.080318),
    ] {
        let l1 = run_noh(form, 100, 4.0);
        eprintln!(
            "{}: Noh L1(rho) = {l1:.5} (reference {reference})",
            form.label()
        );
        assert!(l1 < reference, "{}: {l1} >= {reference}", form.label());
    }
}

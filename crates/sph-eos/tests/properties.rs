//! Property tests of the `EquationOfState` contract for every built-in EOS over its valid
//! domain, Tillotson continuity across its regime boundaries, and the limits contract.
//!
//! The per-state checks and their finite-difference tolerance (FD_TOL = 1e-6 of the pressure
//! scale, with reasoning) live in `sph_eos::consistency`, shared with third-party crates.

use proptest::prelude::*;
use sph_eos::consistency::{C2Rule, check_state};
use sph_eos::{
    EquationOfState, GammaLawGas, Isothermal, LimitMode, Limited, MieGruneisen, Murnaghan,
    Polytropic, PressureLimits, StiffenedGas, Tillotson, TillotsonRegime, library,
};

fn ok(r: Result<(), String>) -> Result<(), TestCaseError> {
    r.map_err(TestCaseError::fail)
}

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn gamma_law_contract(gamma in 1.01f64..3.0, rho in log_uniform(1e-4, 1e4),
                          u in log_uniform(1e-3, 1e8)) {
        let eos = GammaLawGas::new(gamma).unwrap();
        ok(check_state(&eos, rho, u, 0.0, C2Rule::MaxZero, true))?;
        prop_assert_eq!(eos.ideal_gamma(), Some(gamma));
        prop_assert!((eos.gamma_effective(rho, u) - gamma).abs() < 1e-15);
    }

    #[test]
    fn stiffened_gas_contract(gamma in 1.1f64..7.0, p0 in 0.0f64..1e9,
                              rho in 1.0f64..3000.0, u in log_uniform(1.0, 1e7)) {
        let eos = StiffenedGas::new(gamma, p0).unwrap();
        ok(check_state(&eos, rho, u, p0 / rho, C2Rule::MaxZero, true))?;
        // Closed form c² = γ(P + P0)/ρ (eq. 29, corrected sign), where it is positive.
        let want = (gamma * (eos.pressure(rho, u) + p0) / rho).max(0.0);
        prop_assert!((eos.sound_speed_squared(rho, u) - want).abs() <= 1e-12 * want.max(1.0));
    }

    #[test]
    fn polytropic_contract(k in log_uniform(1e-3, 1e3), n in 0.5f64..5.0,
                           rho in log_uniform(1e-3, 1e3)) {
        let eos = Polytropic::new(k, n).unwrap();
        ok(check_state(&eos, rho, 1.0, 1.0, C2Rule::MaxZero, false))?;
    }

    #[test]
    fn isothermal_contract(k in log_uniform(1e-2, 1e8), rho in log_uniform(1e-3, 1e3)) {
        let eos = Isothermal::new(k).unwrap();
        ok(check_state(&eos, rho, 1.0, 1.0, C2Rule::MaxZero, false))?;
        prop_assert_eq!(eos.sound_speed_squared(rho, 0.0), k);
    }

    #[test]
    fn murnaghan_contract(rho0 in 500.0f64..10000.0, k in log_uniform(1e8, 1e12),
                          n in 1.0f64..10.0, eta in 0.6f64..1.6) {
        let eos = Murnaghan::new(rho0, k, n, 0.5, 2.0).unwrap();
        ok(check_state(&eos, eta * rho0, 1.0, 1.0, C2Rule::MaxZero, false))?;
    }

    #[test]
    fn gruneisen_contract(steel in any::<bool>(), eta in 0.5f64..2.5, f in -1.0f64..1.0) {
        let eos: MieGruneisen = if steel { library::gruneisen_steel() } else { library::gruneisen_aluminum() };
        // Keep the stencil off the u = 0 jump of the compression branch.
        let u_s = 1e6;
        let u = if f.abs() < 1e-3 { 1e-3 * u_s } else { f * 5.0 * u_s };
        let rho = eta * eos.params().rho0;
        ok(check_state(&eos, rho, u, u_s, C2Rule::Abs, true))?;
    }

    #[test]
    fn tillotson_contract_in_every_regime(
        mat in 0usize..6, regime in 0usize..4, x in 0.0f64..1.0, y in 0.0f64..1.0,
    ) {
        let eos = library::tillotson(library::TILLOTSON_MATERIALS[mat]).unwrap();
        let q = eos.params();
        // States strictly inside one regime, ≥ 1e-4 (relative) from its boundaries so the
        // finite-difference stencil (1e-6) never straddles one.
        let expanded_eta = 0.3 + 0.6999 * x;
        let (eta, u, want) = match regime {
            0 => (1.0001 + 3.0 * x, 3.0 * q.eps_cv * y, TillotsonRegime::Compressed),
            1 => {
                // Include u < 0 (ε = 0): f ∈ [−1, −1e-3] ∪ [1e-3, 0.9999].
                let f = -1.0 + 1.9999 * y;
                let f = if f.abs() < 1e-3 { 1e-3 } else { f };
                (expanded_eta, f * q.eps_iv, TillotsonRegime::ColdExpanded)
            }
            2 => (expanded_eta, q.eps_iv + (q.eps_cv - q.eps_iv) * (1e-4 + 0.9998 * y), TillotsonRegime::Blended),
            _ => (expanded_eta, q.eps_cv * (1.0001 + 9.0 * y), TillotsonRegime::HotExpanded),
        };
        let rho = eta * q.rho0;
        prop_assert_eq!(eos.regime(rho, u), want);
        ok(check_state(&eos, rho, u, q.eps_iv, C2Rule::Floor(eos.c2_floor()), true))?;
    }

    /// Tillotson P is continuous across ρ/ρ0 = 1, u = ε_iv and u = ε_cv: the jump over a
    /// relative gap of 1e-10 must be ≤ 1e-7 of the pressure scale (a smooth function changes
    /// by ~1e-10 S · κ; a genuine discontinuity by O(S)).
    #[test]
    fn tillotson_is_continuous_across_regime_boundaries(
        mat in 0usize..6, x in 0.0f64..1.0, y in 0.0f64..1.0,
    ) {
        let eos = library::tillotson(library::TILLOTSON_MATERIALS[mat]).unwrap();
        let q = eos.params();
        let d = 1e-10;
        let scale = |rho: f64, u: f64| {
            eos.pressure(rho, u).abs() + rho * eos.dp_drho(rho, u).abs()
                + u.abs().max(q.eps_iv) * eos.dp_du(rho, u).abs()
        };
        // ρ/ρ0 = 1 at any energy.
        let u = 3.0 * q.eps_cv * y;
        let (lo, at, hi) = (q.rho0 * (1.0 - d), q.rho0, q.rho0 * (1.0 + d));
        let s = scale(at, u);
        prop_assert!((eos.pressure(lo, u) - eos.pressure(hi, u)).abs() <= 1e-7 * s);
        prop_assert!((eos.pressure(at, u) - eos.pressure(lo, u)).abs() <= 1e-7 * s);
        // u = ε_iv and u = ε_cv at any expanded density.
        let rho = q.rho0 * (0.3 + 0.6999 * x);
        for e in [q.eps_iv, q.eps_cv] {
            let s = scale(rho, e);
            let (pl, pa, ph) = (eos.pressure(rho, e * (1.0 - d)), eos.pressure(rho, e), eos.pressure(rho, e * (1.0 + d)));
            prop_assert!((pl - ph).abs() <= 1e-7 * s, "jump at u={} rho={}: {} vs {}", e, rho, pl, ph);
            prop_assert!((pa - pl).abs() <= 1e-7 * s);
        }
    }

    /// Limits contract: P within [min, max] (or 0 in zero mode), zero derivatives where a
    /// limit binds, the unlimited sound speed, and an inverse wherever P is reachable.
    #[test]
    fn limits_contract(min in -1e9f64..1e8, width in 1e5f64..2e9, zero in any::<bool>(),
                       rho in 900.0f64..1100.0, u in log_uniform(1e3, 1e7)) {
        let inner = library::water_stiffened();
        let mode = if zero { LimitMode::Zero } else { LimitMode::Floor };
        let lim = PressureLimits { min, max: min + width, mode };
        let eos = Limited::new(inner, lim).unwrap();
        let raw = inner.pressure(rho, u);
        let p = eos.pressure(rho, u);
        let active = raw < lim.min || raw > lim.max;
        if active {
            prop_assert!(p == lim.max || p == lim.min || (zero && p == 0.0));
            prop_assert_eq!(eos.dp_drho(rho, u), 0.0);
            prop_assert_eq!(eos.dp_du(rho, u), 0.0);
        } else {
            prop_assert_eq!(p, raw);
            prop_assert_eq!(eos.dp_du(rho, u), inner.dp_du(rho, u));
            let u2 = eos.specific_energy(rho, p).unwrap();
            prop_assert!((u2 - u).abs() <= 1e-9 * u.max(inner.p0() / rho));
        }
        prop_assert_eq!(eos.sound_speed(rho, u), inner.sound_speed(rho, u));
        prop_assert_eq!(eos.bulk_modulus(rho, u), inner.bulk_modulus(rho, u));
        // Whatever specific_energy returns reproduces the requested (limited) pressure.
        if let Ok(u2) = eos.specific_energy(rho, p) {
            prop_assert!((eos.pressure(rho, u2) - p).abs() <= 1e-6 * (p.abs() + inner.p0()));
        }
    }
}

#[test]
fn tillotson_is_clamped_under_tension_and_compression() {
    let eos = library::tillotson("basalt").unwrap();
    let b = eos.bounds();
    let rho0 = b.rho0();
    for (outside, bound) in [
        (0.5 * b.eta_min(), b.eta_min()),
        (2.0 * b.eta_max(), b.eta_max()),
    ] {
        for u in [0.0, 1e7, 1e8] {
            assert_eq!(
                eos.pressure(outside * rho0, u),
                eos.pressure(bound * rho0, u)
            );
            assert_eq!(eos.dp_drho(outside * rho0, u), 0.0);
            // Sound speed of the clamped state (finite, ≥ the floor), not zero.
            let c2 = eos.sound_speed_squared(outside * rho0, u);
            assert_eq!(c2, eos.sound_speed_squared(bound * rho0, u));
            assert!(c2.is_finite() && c2 >= eos.c2_floor());
        }
    }
}

#[test]
fn tillotson_pressure_is_increasing_in_u_except_basalt_blend() {
    // The inverse u(ρ, P) is unique only where P(ρ, ·) is increasing. Scan every library
    // material on η ∈ [0.05, 2], u ∈ [0, 10 ε_cv]. The only exception is basalt (its ε0 is
    // 30× the others', so ω ≈ 1 and the bρε/ω term that the blend fades out by e^{−αχ²}
    // is large): there ∂P/∂u < 0 in part of the blended region at η < 0.7. This documents
    // that artifact of the linear blend of spec §8.
    for name in library::TILLOTSON_MATERIALS {
        let eos: Tillotson = library::tillotson(name).unwrap();
        let q = eos.params();
        let mut decreasing = 0;
        for i in 0..=195 {
            let rho = q.rho0 * (0.05 + 0.01 * i as f64);
            for j in 0..=400 {
                let u = 10.0 * q.eps_cv * j as f64 / 400.0;
                if eos.dp_du(rho, u) <= 0.0 {
                    decreasing += 1;
                    assert_eq!(name, "basalt", "dP/du <= 0 at rho={rho} u={u}");
                    assert_eq!(eos.regime(rho, u), TillotsonRegime::Blended);
                    assert!(rho < 0.7 * q.rho0);
                }
            }
        }
        assert_eq!(decreasing > 0, name == "basalt", "{name}");
    }
}

//! Exact Riemann solver against published / independently derived values
//! (validation.md §1.2, §7.2, §7.3) and against conservation laws.
//!
//! Tolerances: the reference values are quoted to 5–6 significant digits, so a relative
//! tolerance of 1e-5 (or half a unit of the last quoted digit) is the tightest the
//! references support; the solver itself converges p* to 1e-12 relative. Independent checks
//! (Rankine–Hugoniot fluxes, Riemann invariants, the pressure equation) are exact identities
//! of the solution and are checked to 1e-10 relative, which leaves room only for rounding.

use proptest::prelude::*;
use sph_analysis::{
    AnalysisError, GasState, RiemannSolution, Sample, StiffenedGas, Wave, normal_shock,
    pressure_function, shifted_pressure_function, solve,
};

fn ideal(rho: f64, u: f64, p: f64) -> GasState {
    GasState::ideal(rho, u, p, 1.4).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// |value − quoted| ≤ half a unit of the last quoted digit (`unit`), plus 1e-9 relative
/// slack for the binary representation of the quoted number.
fn assert_digits(what: &str, value: f64, quoted: f64, unit: f64) {
    assert!(
        (value - quoted).abs() <= 0.5 * unit + 1e-9 * quoted.abs(),
        "{what}: {value} vs quoted {quoted} (±{})",
        0.5 * unit
    );
}

struct Toro {
    l: (f64, f64, f64),
    r: (f64, f64, f64),
    t: f64,
    star: [f64; 4], // p*, u*, ρ*L, ρ*R
}

const TORO: [Toro; 5] = [
    Toro {
        l: (1.0, 0.0, 1.0),
        r: (0.125, 0.0, 0.1),
        t: 0.25,
        star: [0.303130, 0.927453, 0.426319, 0.265574],
    },
    Toro {
        l: (1.0, -2.0, 0.4),
        r: (1.0, 2.0, 0.4),
        t: 0.15,
        star: [0.00189387, 0.0, 0.0218521, 0.0218521],
    },
    Toro {
        l: (1.0, 0.0, 1000.0),
        r: (1.0, 0.0, 0.01),
        t: 0.012,
        star: [460.894, 19.5975, 0.575062, 5.99924],
    },
    Toro {
        l: (1.0, 0.0, 0.01),
        r: (1.0, 0.0, 100.0),
        t: 0.035,
        star: [46.0950, -6.19633, 5.99242, 0.575113],
    },
    Toro {
        l: (5.99924, 19.5975, 460.894),
        r: (5.99242, -6.19633, 46.0950),
        t: 0.035,
        star: [1691.65, 8.68977, 14.2823, 31.0426],
    },
];

fn toro(i: usize) -> RiemannSolution {
    let c = &TORO[i];
    solve(&ideal(c.l.0, c.l.1, c.l.2), &ideal(c.r.0, c.r.1, c.r.2)).unwrap()
}

#[test]
fn toro_tests_star_values() {
    for (i, c) in TORO.iter().enumerate() {
        let s = toro(i);
        let got = [s.p_star, s.u_star, s.rho_star_left, s.rho_star_right];
        for (k, (g, q)) in got.iter().zip(c.star).enumerate() {
            if q == 0.0 {
                // Test 2 is symmetric: u* = 0 exactly (up to rounding of f_R − f_L).
                assert!(g.abs() < 1e-14, "test {} quantity {k}: {g}", i + 1);
            } else {
                assert!(rel(*g, q) < 1e-5, "test {} quantity {k}: {g} vs {q}", i + 1);
            }
        }
    }
}

/// Wave positions x = x0 + speed·t with x0 = 0.5 (validation.md §1.2, 5 decimals → 1e-5).
#[test]
fn toro_tests_wave_positions() {
    let pos = |i: usize, v: f64| 0.5 + v * TORO[i].t;
    let fan = |w: Wave| match w {
        Wave::Rarefaction { head, tail } => (head, tail),
        Wave::Shock { .. } => panic!("expected a rarefaction"),
    };
    let shock = |w: Wave| match w {
        Wave::Shock { speed } => speed,
        Wave::Rarefaction { .. } => panic!("expected a shock"),
    };
    let close = |a: f64, b: f64| assert!((a - b).abs() < 1e-5, "{a} vs {b}");
    let s = toro(0);
    let (h, t) = fan(s.left_wave);
    close(pos(0, h), 0.20420);
    close(pos(0, t), 0.48243);
    close(pos(0, s.u_star), 0.73186);
    close(pos(0, shock(s.right_wave)), 0.93804);
    let s = toro(1);
    let (h, t) = fan(s.left_wave);
    close(pos(1, h), 0.08775);
    close(pos(1, t), 0.44775);
    let (h, t) = fan(s.right_wave);
    close(pos(1, t), 0.55225);
    close(pos(1, h), 0.91225);
    let s = toro(2);
    let (h, t) = fan(s.left_wave);
    close(pos(2, h), 0.05100);
    close(pos(2, t), 0.33320);
    close(pos(2, s.u_star), 0.73517);
    close(pos(2, shock(s.right_wave)), 0.78221);
    let s = toro(3);
    close(pos(3, shock(s.left_wave)), 0.23969);
    close(pos(3, s.u_star), 0.28313);
    let (h, t) = fan(s.right_wave);
    close(pos(3, t), 0.65388);
    close(pos(3, h), 0.91413);
    let s = toro(4);
    close(pos(4, shock(s.left_wave)), 0.52764);
    close(pos(4, s.u_star), 0.80414);
    close(pos(4, shock(s.right_wave)), 0.92878);
}

#[test]
fn shock_mach_numbers() {
    // validation.md §1.2 quotes them to 3–4 digits.
    assert_digits("Sod", toro(0).shock_mach(true).unwrap(), 1.656, 1e-3);
    assert_digits("Test 3", toro(2).shock_mach(true).unwrap(), 198.8, 0.1);
    assert_digits("Test 4", toro(3).shock_mach(false).unwrap(), 62.9, 0.1);
    assert!(toro(0).shock_mach(false).is_none());
}

/// Sod pointwise values at t = 0.2 (validation.md §1.2). Quoted to 6 decimals, so rounding
/// alone allows 5e-7; the gate is 1e-6 absolute. Positions are quoted to 5 decimals (1e-5).
#[test]
fn sod_pointwise_values() {
    let sod = solve(&ideal(1.0, 0.0, 1.0), &ideal(0.125, 0.0, 0.1)).unwrap();
    let check = |x: f64, want: (f64, f64, f64)| {
        let s = sod.sample_at(x, 0.5, 0.2).unwrap();
        for (g, w) in [(s.rho, want.0), (s.u, want.1), (s.p, want.2)] {
            assert!((g - w).abs() < 1e-6, "x = {x}: {g} vs {w}");
        }
    };
    check(0.3, (0.877453, 0.152680, 0.832747));
    check(0.4, (0.602938, 0.569347, 0.492472));
    for x in [0.49, 0.55, 0.68] {
        check(x, (0.426319, 0.927453, 0.303130));
    }
    for x in [0.69, 0.75, 0.85] {
        check(x, (0.265574, 0.927453, 0.303130));
    }
    check(0.9, (0.125, 0.0, 0.1));
    check(0.1, (1.0, 0.0, 1.0));
    let Wave::Rarefaction { head, tail } = sod.left_wave else {
        panic!("Sod has a left rarefaction")
    };
    let Wave::Shock { speed } = sod.right_wave else {
        panic!("Sod has a right shock")
    };
    for (v, want) in [
        (head, 0.26336),
        (tail, 0.48595),
        (sod.u_star, 0.68549),
        (speed, 0.85043),
    ] {
        assert!((0.5 + 0.2 * v - want).abs() < 1e-5, "{v} -> {want}");
    }

    let g53 = |rho, u, p| GasState::ideal(rho, u, p, 5.0 / 3.0).unwrap();
    let sod53 = solve(&g53(1.0, 0.0, 1.0), &g53(0.125, 0.0, 0.1)).unwrap();
    for (x, want) in [
        (0.3, (0.840295, 0.218246, 0.748260)),
        (0.4, (0.607268, 0.593246, 0.435479)),
    ] {
        let s = sod53.sample_at(x, 0.5, 0.2).unwrap();
        for (g, w) in [(s.rho, want.0), (s.u, want.1), (s.p, want.2)] {
            assert!((g - w).abs() < 1e-6, "γ=5/3 x = {x}: {g} vs {w}");
        }
    }
}

#[test]
fn sod_variants_star_values() {
    type Prim = (f64, f64, f64);
    let cases: [(f64, Prim, Prim, [f64; 4]); 3] = [
        (
            5.0 / 3.0,
            (1.0, 0.0, 1.0),
            (0.125, 0.0, 0.1),
            [0.293945, 0.841195, 0.479689, 0.229806],
        ),
        (
            5.0 / 3.0,
            (1.0, 0.0, 1.0),
            (0.25, 0.0, 0.1795),
            [0.421735, 0.614215, 0.595695, 0.409402],
        ),
        (
            1.4,
            (1.0, 0.0, 1.0),
            (0.25, 0.0, 0.1795),
            [0.429346, 0.673103, 0.546663, 0.457328],
        ),
    ];
    for (g, l, r, want) in cases {
        let s = solve(
            &GasState::ideal(l.0, l.1, l.2, g).unwrap(),
            &GasState::ideal(r.0, r.1, r.2, g).unwrap(),
        )
        .unwrap();
        let got = [s.p_star, s.u_star, s.rho_star_left, s.rho_star_right];
        for (a, b) in got.iter().zip(want) {
            assert!(rel(*a, b) < 1e-5, "γ={g}: {a} vs {b}");
        }
    }
}

#[test]
fn vacuum_is_flagged_and_test_2_is_not() {
    match solve(&ideal(1.0, -5.0, 0.4), &ideal(1.0, 5.0, 0.4)) {
        Err(AnalysisError::Vacuum {
            delta_u,
            critical_delta_u,
            p_min,
        }) => {
            // Pressure-positivity condition: critical Δu = 2(c_L + c_R)/(γ − 1).
            let c = (1.4f64 * 0.4).sqrt();
            assert_eq!(delta_u, 10.0);
            assert!(rel(critical_delta_u, 4.0 * c / 0.4) < 1e-14);
            assert_eq!(p_min, 0.0);
        }
        other => panic!("expected vacuum, got {other:?}"),
    }
    assert!(solve(&ideal(1.0, -2.0, 0.4), &ideal(1.0, 2.0, 0.4)).is_ok());
    // Just below the critical jump there is a (tiny) star pressure, just above there is not.
    let c = (1.4f64 * 0.4).sqrt();
    let crit = 4.0 * c / 0.4;
    let near = solve(
        &ideal(1.0, -0.5 * crit * (1.0 - 1e-6), 0.4),
        &ideal(1.0, 0.5 * crit * (1.0 - 1e-6), 0.4),
    )
    .unwrap();
    assert!(near.p_star > 0.0 && near.p_star < 1e-30);
    assert!(
        solve(
            &ideal(1.0, -0.5 * crit * (1.0 + 1e-9), 0.4),
            &ideal(1.0, 0.5 * crit * (1.0 + 1e-9), 0.4)
        )
        .is_err()
    );
}

fn water(p_inf: f64) -> GasState {
    GasState::new(1000.0, 0.0, 1e9, StiffenedGas::new(4.4, p_inf).unwrap()).unwrap()
}

fn air() -> GasState {
    ideal(50.0, 0.0, 1e5)
}

/// Water–air shock tube (validation.md §7.3), each value to half a unit of its last digit.
#[test]
fn water_air_tube() {
    let s = solve(&water(6.6e8), &air()).unwrap();
    assert_digits("p*", s.p_star, 1.33529e7, 1e2);
    assert_digits("u*", s.u_star, 467.92, 1e-2);
    assert_digits("rho* water", s.rho_star_left, 814.59, 1e-2);
    assert_digits("rho* air", s.rho_star_right, 287.46, 1e-2);
    let Wave::Shock { speed } = s.right_wave else {
        panic!("air shock expected")
    };
    assert_digits("air shock", speed, 566.45, 1e-2);
    let Wave::Rarefaction { head, tail } = s.left_wave else {
        panic!("water rarefaction expected")
    };
    assert_digits("head", head, -2702.6, 0.1);
    assert_digits("tail", tail, -1439.2, 0.1);
    // Energy from the material EOS on each side of the contact.
    let w = s.sample(s.u_star - 1e-9);
    let a = s.sample(s.u_star + 1e-9);
    assert!(rel(w.e, (w.p + 4.4 * 6.6e8) / (3.4 * w.rho)) < 1e-14);
    assert!(rel(a.e, a.p / (0.4 * a.rho)) < 1e-14);

    let s = solve(&water(6e8), &air()).unwrap();
    assert_digits("p* (6e8)", s.p_star, 1.41905e7, 1e2);
    assert_digits("u* (6e8)", s.u_star, 482.61, 1e-2);
    assert_digits("rho*w (6e8)", s.rho_star_left, 804.44, 1e-2);
    assert_digits("rho*a (6e8)", s.rho_star_right, 288.17, 1e-2);
    let Wave::Shock { speed } = s.right_wave else {
        panic!("air shock expected")
    };
    assert_digits("shock (6e8)", speed, 583.93, 1e-2);
}

#[test]
fn stiffened_gas_tension_and_cavitation() {
    let eos = StiffenedGas::new(6.2, 3.43e8).unwrap();
    let w = |u: f64| GasState::new(1000.0, u, 1e5, eos).unwrap();
    // Water pulled apart at ±10 m/s: the star state is in tension (p* < 0) but p* + P∞ > 0.
    let s = solve(&w(-10.0), &w(10.0)).unwrap();
    assert!(s.p_star < 0.0 && s.p_star + 3.43e8 > 0.0, "{}", s.p_star);
    let (fl, _) = pressure_function(&s.left, s.p_star);
    let (fr, _) = pressure_function(&s.right, s.p_star);
    assert!((fl + fr + 20.0).abs() < 1e-10 * 20.0);
    // Pulled apart faster than 2·2c/(γ−1) it cavitates.
    let c = eos.sound_speed(1000.0, 1e5);
    let u = 2.0 * c / 5.2 * 1.001;
    assert!(matches!(
        solve(&w(-u), &w(u)),
        Err(AnalysisError::Vacuum { p_min, .. }) if p_min == -3.43e8
    ));
}

/// Mach ~10³ planar collision (validation.md §1.2: p*=1.33334, ρ*=3.99999, S=0.333335).
#[test]
fn mach_thousand_collision() {
    let g = |u: f64, p0: f64| GasState::ideal(1.0, u, p0, 5.0 / 3.0).unwrap();
    let s = solve(&g(1.0, 1e-6), &g(-1.0, 1e-6)).unwrap();
    assert_digits("p*", s.p_star, 1.33334, 1e-5);
    assert_digits("rho*", s.rho_star_left, 3.99999, 1e-5);
    let Wave::Shock { speed } = s.right_wave else {
        panic!("shock expected")
    };
    assert_digits("S", speed, 0.333335, 1e-6);
    assert_digits("Mach", s.shock_mach(true).unwrap(), 1033.0, 1.0);
    let s = solve(&g(1.0, 1.07e-6), &g(-1.0, 1.07e-6)).unwrap();
    assert_digits("Mach", s.shock_mach(false).unwrap(), 998.0, 1.0);
}

/// Flux continuity across a shock moving at S between states a (outer) and b (star):
/// mass ρ(u−S), momentum ρ(u−S)² + p, energy ρ(u−S)(e + p/ρ + ½(u−S)²).
fn check_rankine_hugoniot(a: Sample, b: Sample, s: f64) {
    let m = |q: Sample| q.rho * (q.u - s);
    let mom = |q: Sample| q.rho * (q.u - s).powi(2) + q.p;
    let en = |q: Sample| m(q) * (q.e + q.p / q.rho + 0.5 * (q.u - s).powi(2));
    let scale_m = (m(a).abs()).max(m(b).abs());
    assert!((m(a) - m(b)).abs() <= 1e-10 * scale_m, "mass flux");
    assert!(
        (mom(a) - mom(b)).abs() <= 1e-10 * mom(a).abs().max(mom(b).abs()),
        "momentum flux"
    );
    // The energy flux is checked with the stiffened-gas total enthalpy, which includes the
    // P∞ terms of e; its scale is the largest term.
    let scale_e = [en(a), en(b)].iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!((en(a) - en(b)).abs() <= 1e-10 * scale_e, "energy flux");
}

fn all_cases() -> Vec<RiemannSolution> {
    let mut v: Vec<_> = (0..5).map(toro).collect();
    v.push(solve(&water(6.6e8), &air()).unwrap());
    v.push(solve(&water(6e8), &air()).unwrap());
    let g = |u: f64| GasState::ideal(1.0, u, 1e-6, 5.0 / 3.0).unwrap();
    v.push(solve(&g(1.0), &g(-1.0)).unwrap());
    v
}

#[test]
fn rankine_hugoniot_holds_across_every_shock() {
    let mut n = 0;
    for s in all_cases() {
        for (w, side) in [(s.left_wave, -1.0), (s.right_wave, 1.0)] {
            if let Wave::Shock { speed } = w {
                let outer = s.sample(speed + side * 1e-9 * (1.0 + speed.abs()));
                let inner = s.sample(speed - side * 1e-9 * (1.0 + speed.abs()));
                check_rankine_hugoniot(outer, inner, speed);
                n += 1;
            }
        }
    }
    assert_eq!(n, 9, "shocks checked");
}

/// Across a left (right) fan the invariant u + 2c/(γ−1) (u − 2c/(γ−1)) and the entropy
/// (p + P∞)/ρ^γ are constant from the outer state through the fan to the star state.
#[test]
fn riemann_invariants_across_every_fan() {
    let mut n = 0;
    for s in all_cases() {
        for (w, st, sign) in [(s.left_wave, s.left, -1.0), (s.right_wave, s.right, 1.0)] {
            let Wave::Rarefaction { head, tail } = w else {
                continue;
            };
            let g = st.eos.gamma;
            let inv = |q: Sample| {
                let c = st.eos.sound_speed(q.rho, q.p);
                (
                    q.u + sign * -2.0 * c / (g - 1.0),
                    (q.p + st.eos.p_inf) / q.rho.powf(g),
                )
            };
            let (j0, s0) = inv(Sample {
                rho: st.rho,
                u: st.u,
                p: st.p,
                e: 0.0,
            });
            let mut xs: Vec<f64> = (0..=20)
                .map(|k| head + (tail - head) * k as f64 / 20.0)
                .collect();
            // A point in the star region next to the tail.
            xs.push(tail - sign * 1e-9 * (1.0 + tail.abs()));
            for xi in xs {
                let (j, e) = inv(s.sample(xi));
                let scale = j0.abs().max(st.sound_speed()).max(st.u.abs());
                assert!(
                    (j - j0).abs() <= 1e-10 * scale,
                    "invariant {j} vs {j0} at ξ={xi}"
                );
                assert!(
                    (e - s0).abs() <= 1e-10 * s0,
                    "entropy {e} vs {s0} at ξ={xi}"
                );
            }
            n += 1;
        }
    }
    assert_eq!(n, 7, "fans checked");
}

#[test]
fn invalid_input_is_a_typed_error() {
    let name_of = |r: Result<GasState, AnalysisError>| match r {
        Err(AnalysisError::InvalidParameter { name, .. }) => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    };
    assert_eq!(name_of(GasState::ideal(0.0, 0.0, 1.0, 1.4)), "rho");
    assert_eq!(name_of(GasState::ideal(-1.0, 0.0, 1.0, 1.4)), "rho");
    assert_eq!(name_of(GasState::ideal(1.0, f64::NAN, 1.0, 1.4)), "u");
    assert_eq!(name_of(GasState::ideal(1.0, 0.0, 0.0, 1.4)), "p");
    assert_eq!(name_of(GasState::ideal(1.0, 0.0, 1.0, 1.0)), "gamma");
    assert_eq!(name_of(GasState::ideal(1.0, 0.0, f64::INFINITY, 1.4)), "p");
    let eos = StiffenedGas::new(4.4, 6e8).unwrap();
    assert_eq!(name_of(GasState::new(1000.0, 0.0, -6e8, eos)), "p");
    assert!(GasState::new(1000.0, 0.0, -5e8, eos).is_ok());
    assert!(StiffenedGas::new(4.4, -1.0).is_err());
    // A hand-built invalid state is rejected by the solver too.
    let bad = GasState {
        rho: -1.0,
        ..ideal(1.0, 0.0, 1.0)
    };
    assert!(matches!(
        solve(&bad, &ideal(1.0, 0.0, 1.0)),
        Err(AnalysisError::InvalidParameter { name: "rho", .. })
    ));
    let s = toro(0);
    assert!(s.sample_at(0.5, 0.5, 0.0).is_err());
}

/// Normal shock M = 2.4, γ = 1.4 (validation.md §7.2, quoted to 4–5 digits).
#[test]
fn normal_shock_relations() {
    let pre = ideal(1.17, 0.0, 1.01e5);
    let s = normal_shock(&pre, 2.4).unwrap();
    assert_digits("p2/p1", s.p / 1.01e5, 6.5533, 1e-4);
    assert_digits("rho2/rho1", s.rho / 1.17, 3.2119, 1e-4);
    for (rho1, p1, c1, ss, p2, rho2, u2) in [
        (1.17, 1.01e5, 347.6, 834.3, 0.6619e6, 3.758, 574.6),
        (1.225, 1.01e5, 339.8, 815.4, 0.6619e6, 3.935, 561.5),
        (1.2, 1.01325e5, 343.8, 825.1, 0.6640e6, 3.854, 568.3),
    ] {
        let s = normal_shock(&ideal(rho1, 0.0, p1), 2.4).unwrap();
        // The table's c₁ = 339.8 for ρ₁ = 1.225 is sqrt(1.4·1.01e5/1.225) = 339.748 rounded
        // twice (339.75 → 339.8), so c₁ gets ±1 unit of the last digit; the shock speed
        // M·c₁ = 815.395 in the same row confirms 339.748.
        assert_digits("c1", s.pre_sound_speed, c1, 0.2);
        // Likewise the third row's S = 825.1 is 2.4 × the rounded c₁ 343.8 (= 825.12); the
        // unrounded value is 825.17. S gets ±1 unit too.
        assert_digits("S", s.shock_speed, ss, 0.2);
        assert_digits("p2", s.p, p2, 1e2);
        assert_digits("rho2", s.rho, rho2, 1e-3);
        assert_digits("u2", s.u, u2, 0.1);
        // Independent check: the exact Riemann solver driven by the post-shock state (as a
        // piston) reproduces the same shock.
        let post = ideal(s.rho, s.u, s.p);
        let r = solve(&post, &ideal(rho1, 0.0, p1)).unwrap();
        assert!(rel(r.p_star, s.p) < 1e-10 && rel(r.u_star, s.u) < 1e-10);
        let Wave::Shock { speed } = r.right_wave else {
            panic!("shock expected")
        };
        assert!(rel(speed, s.shock_speed) < 1e-10);
    }
    assert!(normal_shock(&pre, 0.9).is_err());
    assert!(normal_shock(&pre, f64::NAN).is_err());
}

fn state_strategy() -> impl Strategy<Value = GasState> {
    (
        -3.0f64..3.0,   // log10 rho
        -10.0f64..10.0, // u
        -4.0f64..4.0,   // log10 p: pressure ratios up to 1e8
        1.05f64..7.0,   // gamma
        prop_oneof![Just(0.0), -3.0f64..3.0]
            .prop_map(|e: f64| if e == 0.0 { 0.0 } else { 10f64.powf(e) }),
    )
        .prop_map(|(lr, u, lp, g, pinf)| {
            GasState::new(
                10f64.powf(lr),
                u,
                10f64.powf(lp),
                StiffenedGas::new(g, pinf).unwrap(),
            )
            .unwrap()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// For random non-vacuum states (pressure ratios up to 10⁸, density ratios up to 10⁶,
    /// Mach numbers up to ~10³, two different stiffened gases),
    /// p* solves the pressure equation and the sampled solution is monotone in each wave.
    #[test]
    fn star_state_solves_the_pressure_equation(l in state_strategy(), r in state_strategy()) {
        let s = match solve(&l, &r) {
            Ok(s) => s,
            Err(AnalysisError::Vacuum { .. }) => return Err(TestCaseError::reject("vacuum")),
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        // Evaluated at the per-side shifted star pressures, which the solver keeps exact
        // even where p* + P∞ is below the resolution of p* (near cavitation).
        let (fl, _) = shifted_pressure_function(&l, s.pi_star_left);
        let (fr, _) = shifted_pressure_function(&r, s.pi_star_right);
        let pinf = l.eos.p_inf.max(r.eos.p_inf);
        for (pi, pk) in [(s.pi_star_left, l.eos.p_inf), (s.pi_star_right, r.eos.p_inf)] {
            prop_assert!((pi - pk - s.p_star).abs() <= 1e-13 * (s.p_star.abs() + pinf));
        }
        prop_assert!(s.iterations <= 40, "{} iterations", s.iterations);
        let scale = (r.u - l.u).abs() + l.sound_speed() + r.sound_speed();
        prop_assert!((fl + fr + r.u - l.u).abs() <= 1e-10 * scale);
        // u* is consistent from both sides: u* = u_L − f_L = u_R + f_R.
        prop_assert!((s.u_star - (l.u - fl)).abs() <= 1e-10 * scale);
        prop_assert!((s.u_star - (r.u + fr)).abs() <= 1e-10 * scale);

        // Monotonicity: sample ξ over all waves; on each side of the contact p and u are
        // monotone (direction set by the wave type) and ρ is monotone inside each fan.
        let lo = l.u - 2.0 * l.sound_speed() - 1.0;
        let hi = r.u + 2.0 * r.sound_speed() + 1.0;
        let lo = lo.min(s.u_star - 1.0);
        let hi = hi.max(s.u_star + 1.0);
        let xs: Vec<f64> = (0..=400).map(|k| lo + (hi - lo) * k as f64 / 400.0).collect();
        let tol = |v: f64| 1e-12 * (1.0 + v.abs());
        for w in xs.windows(2) {
            let (a, b) = (s.sample(w[0]), s.sample(w[1]));
            let same_side = (w[0] <= s.u_star) == (w[1] <= s.u_star);
            if !same_side {
                continue;
            }
            // Velocity never decreases with ξ through a shock or a fan (both are
            // compressive/expansive in the right sense): u is non-decreasing on the left of a
            // left rarefaction and non-increasing through a left shock, etc. Pressure is
            // monotone from the outer state to p*.
            let left = w[1] <= s.u_star;
            let (outer_p, wave) = if left { (l.p, s.left_wave) } else { (r.p, s.right_wave) };
            let up = if left { s.p_star >= outer_p } else { s.p_star <= outer_p };
            if up {
                prop_assert!(b.p >= a.p - tol(a.p));
            } else {
                prop_assert!(b.p <= a.p + tol(a.p));
            }
            if let Wave::Rarefaction { .. } = wave {
                // Inside a fan u increases with ξ; ρ follows p.
                prop_assert!(b.u >= a.u - tol(a.u));
                if up {
                    prop_assert!(b.rho >= a.rho - tol(a.rho));
                } else {
                    prop_assert!(b.rho <= a.rho + tol(a.rho));
                }
            }
        }
    }
}

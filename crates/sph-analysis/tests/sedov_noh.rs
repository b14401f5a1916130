//! Sedov–Taylor and Noh solutions against validation.md §2 and §3.

use proptest::prelude::*;
use sph_analysis::{
    AnalysisError, Geometry, NohSolution, SedovSolution, sedov_alpha, sedov_normalized_profile,
};

const G53: f64 = 5.0 / 3.0;

/// α(ν, γ) table of validation.md §2.1, quoted to 6–7 significant digits: rel 1e-5 is
/// the gate the brief sets and sits above the rounding of the quoted values (≤ 1e-6).
#[test]
fn alpha_table() {
    for (g, geo, alpha) in [
        (1.4, Geometry::Planar, 1.077486),
        (1.4, Geometry::Cylindrical, 0.984074),
        (1.4, Geometry::Spherical, 0.851072),
        (G53, Geometry::Planar, 0.602935),
        (G53, Geometry::Cylindrical, 0.564283),
        (G53, Geometry::Spherical, 0.493590),
    ] {
        let a = sedov_alpha(geo, g).unwrap();
        assert!(
            ((a - alpha) / alpha).abs() < 1e-5,
            "{geo:?} γ={g}: {a} vs {alpha}"
        );
    }
}

/// ξ₀ = α^(−1/(ν+2)) from the same table, and the Kamm–Timmes energies that put the shock at
/// R = 0.75 / 1.0 at t = 1 (ρ₀ = 1, γ = 1.4), via `time_for_radius`.
#[test]
fn xi0_and_kamm_timmes_energies() {
    for (g, geo, xi0) in [
        (1.4, Geometry::Planar, 0.975430),
        (1.4, Geometry::Cylindrical, 1.004022),
        (1.4, Geometry::Spherical, 1.032776),
        (G53, Geometry::Planar, 1.183704),
        (G53, Geometry::Cylindrical, 1.153787),
        (G53, Geometry::Spherical, 1.151666),
    ] {
        // With E = ρ₀ = 1, R_s(t = 1) = ξ₀.
        let s = SedovSolution::new(geo, g, 1.0, 1.0).unwrap();
        assert!(
            (s.shock_radius(1.0).unwrap() - xi0).abs() < 1e-5,
            "{geo:?} γ={g}"
        );
    }
    for (geo, r, e) in [
        (Geometry::Cylindrical, 0.75, 0.311367),
        (Geometry::Spherical, 1.0, 0.851072),
    ] {
        let s = SedovSolution::new(geo, 1.4, 1.0, e).unwrap();
        assert!((s.time_for_radius(r).unwrap() - 1.0).abs() < 1e-5);
        assert!((s.shock_radius(1.0).unwrap() - r).abs() < 1e-5);
    }
}

/// Normalised profiles of validation.md §2.1, quoted to 5 decimals. The gate is 1e-4
/// absolute as the brief asks: rounding is 5e-6 and our root solve/quadrature errors are
/// ~1e-12, so the margin only absorbs errors of the independent reference solver.
#[test]
fn normalized_profile_table() {
    type Row = (f64, [[f64; 3]; 4]);
    let table: [Row; 7] = [
        (
            0.2,
            [
                [0.16002, 0.00295, 0.32161],
                [0.16000, 0.00025, 0.30620],
                [0.17143, 0.00010, 0.37292],
                [0.17143, 0.00000, 0.36546],
            ],
        ),
        (
            0.4,
            [
                [0.32096, 0.02383, 0.32491],
                [0.32024, 0.00557, 0.30703],
                [0.34296, 0.00335, 0.37343],
                [0.34287, 0.00032, 0.36551],
            ],
        ),
        (
            0.6,
            [
                [0.49095, 0.08544, 0.34872],
                [0.48498, 0.03561, 0.31811],
                [0.51693, 0.02608, 0.38172],
                [0.51500, 0.00679, 0.36782],
            ],
        ),
        (
            0.8,
            [
                [0.70025, 0.25673, 0.45934],
                [0.68277, 0.15782, 0.39620],
                [0.71203, 0.13106, 0.44722],
                [0.70043, 0.06545, 0.40453],
            ],
        ),
        (
            0.9,
            [
                [0.83684, 0.47616, 0.62188],
                [0.82028, 0.35628, 0.54466],
                [0.83757, 0.31398, 0.57671],
                [0.82181, 0.20537, 0.50771],
            ],
        ),
        (
            0.95,
            [
                [0.91529, 0.67677, 0.76973],
                [0.90479, 0.57471, 0.70552],
                [0.91354, 0.53039, 0.72137],
                [0.90158, 0.41058, 0.65104],
            ],
        ),
        (
            0.99,
            [
                [0.98260, 0.92166, 0.94512],
                [0.98018, 0.88868, 0.92510],
                [0.98187, 0.87082, 0.92731],
                [0.97873, 0.81781, 0.89972],
            ],
        ),
    ];
    let cols = [
        (Geometry::Cylindrical, G53),
        (Geometry::Spherical, G53),
        (Geometry::Cylindrical, 1.4),
        (Geometry::Spherical, 1.4),
    ];
    for (lam, row) in table {
        for ((geo, g), want) in cols.iter().zip(row) {
            let p = sedov_normalized_profile(*geo, *g, lam).unwrap();
            for (got, w) in [p.v, p.rho, p.p].into_iter().zip(want) {
                assert!(
                    (got - w).abs() < 1e-4,
                    "{geo:?} γ={g} λ={lam}: {got} vs {w}"
                );
            }
        }
    }
}

#[test]
fn profile_limits_at_shock_and_centre() {
    for geo in [Geometry::Planar, Geometry::Cylindrical, Geometry::Spherical] {
        for g in [1.2, 1.4, G53, 1.9] {
            // At the shock every normalised quantity is exactly 1 (all x_i = 1).
            let s = sedov_normalized_profile(geo, g, 1.0).unwrap();
            for v in [s.v, s.rho, s.p] {
                assert!((v - 1.0).abs() < 1e-12, "{geo:?} γ={g}: {v}");
            }
            // At the centre ρ = v = 0 and P is finite and positive.
            let c = sedov_normalized_profile(geo, g, 0.0).unwrap();
            assert_eq!(c.rho, 0.0);
            assert_eq!(c.v, 0.0);
            assert!(c.p > 0.0 && c.p < 1.0 && c.p.is_finite());
            // Near the centre v/v₂ → x₁(V₀) λ = (γ+1)/(2γ) λ (the flow is homologous there).
            let lam = 1e-4;
            let n = sedov_normalized_profile(geo, g, lam).unwrap();
            assert!(
                (n.v / lam - (g + 1.0) / (2.0 * g)).abs() < 1e-6,
                "{geo:?} γ={g}"
            );
            assert!(n.rho >= 0.0 && n.rho < 1e-3 && (n.p - c.p).abs() < 1e-6);
        }
    }
}

/// Shock radii of the SWIFT / Spheral setups (validation.md §2.2, quoted to 5 digits).
/// Tolerance: one unit of the last quoted digit. Half a unit is not enough for the first
/// row: α = 0.564283 (the table's own value) gives R_s = 0.2579946, which the reference
/// rounded to 0.25800 rather than 0.25799.
#[test]
fn standard_setup_shock_radii() {
    let s2 = SedovSolution::new(Geometry::Cylindrical, G53, 1.0, 1.0).unwrap();
    let s3 = SedovSolution::new(Geometry::Spherical, G53, 1.0, 1.0).unwrap();
    for (s, t, r) in [
        (&s2, 0.05, 0.25800),
        (&s3, 0.05, 0.34747),
        (&s2, 0.8, 1.0320),
        (&s2, 1.0, 1.1538),
        (&s3, 0.8, 1.0533),
        (&s3, 1.0, 1.1517),
    ] {
        let got = s.shock_radius(t).unwrap();
        let unit = if r < 1.0 { 1e-5 } else { 1e-4 };
        assert!((got - r).abs() <= unit, "t={t}: {got} vs {r}");
    }
}

/// Independent check of α and the profile: the energy integral evaluated by a plain
/// composite midpoint rule on the dimensional state reproduces E, and the post-shock state
/// satisfies the strong-shock jump conditions.
#[test]
fn energy_integral_reproduces_e_and_post_shock_state() {
    for geo in [Geometry::Planar, Geometry::Cylindrical, Geometry::Spherical] {
        let (g, rho0, e0, t) = (1.4, 2.0, 3.0, 0.7);
        let s = SedovSolution::new(geo, g, rho0, e0).unwrap();
        let rs = s.shock_radius(t).unwrap();
        let nu = geo.nu() as i32;
        let n = 4000;
        let dr = rs / n as f64;
        let mut e = 0.0;
        for k in 0..n {
            let r = (k as f64 + 0.5) * dr;
            let st = s.state(r, t).unwrap();
            e += (0.5 * st.rho * st.v * st.v + st.p / (g - 1.0))
                * geo.sphere_measure()
                * r.powi(nu - 1)
                * dr;
        }
        // Midpoint rule error O(dr²) with the steep profile near the shock: ~1e-6.
        assert!(((e - e0) / e0).abs() < 1e-5, "{geo:?}: E = {e}");
        let post = s.post_shock(t).unwrap();
        let sdot = s.shock_speed(t).unwrap();
        // Strong-shock Rankine–Hugoniot: mass ρ₀Ṙ = ρ₂(Ṙ − v₂), momentum ρ₀Ṙ² = ρ₂(Ṙ−v₂)² + P₂.
        assert!((rho0 * sdot - post.rho * (sdot - post.v)).abs() < 1e-12 * rho0 * sdot);
        assert!(
            (rho0 * sdot * sdot - post.rho * (sdot - post.v).powi(2) - post.p).abs()
                < 1e-12 * rho0 * sdot * sdot
        );
        let outside = s.state(1.01 * rs, t).unwrap();
        assert_eq!((outside.rho, outside.v, outside.p), (rho0, 0.0, 0.0));
    }
}

#[test]
fn sedov_invalid_input() {
    assert!(matches!(
        sedov_alpha(Geometry::Spherical, 2.0),
        Err(AnalysisError::InvalidParameter { name: "gamma", .. })
    ));
    assert!(sedov_alpha(Geometry::Spherical, 1.0).is_err());
    assert!(sedov_normalized_profile(Geometry::Planar, 1.4, 1.5).is_err());
    assert!(SedovSolution::new(Geometry::Planar, 1.4, 0.0, 1.0).is_err());
    assert!(SedovSolution::new(Geometry::Planar, 1.4, 1.0, f64::NAN).is_err());
    let s = SedovSolution::new(Geometry::Planar, 1.4, 1.0, 1.0).unwrap();
    assert!(s.state(-1.0, 1.0).is_err());
    assert!(s.state(0.1, 0.0).is_err());
    assert!(Geometry::from_dimension(4).is_err());
}

/// Noh (validation.md §3.1): at t = 0.6, r_s = 0.2; post-shock ρ = 4, 16, 64, u = ½,
/// P = 4/3, 16/3, 64/3; pre-shock ρ just outside = 1, 4, 16 and at r = 0.3: 1, 3, 9.
#[test]
fn noh_reference_values() {
    for (geo, post_rho, pre_edge, pre_03) in [
        (Geometry::Planar, 4.0, 1.0, 1.0),
        (Geometry::Cylindrical, 16.0, 4.0, 3.0),
        (Geometry::Spherical, 64.0, 16.0, 9.0),
    ] {
        let n = NohSolution::new(geo, G53, 1.0, 1.0).unwrap();
        assert!((n.shock_radius(0.6).unwrap() - 0.2).abs() < 1e-15);
        let s = n.state(0.1, 0.6).unwrap();
        assert!((s.rho - post_rho).abs() < 1e-12 * post_rho);
        assert_eq!(s.v, 0.0);
        assert!((s.u - 0.5).abs() < 1e-15);
        assert!((s.p - post_rho / 3.0).abs() < 1e-12 * post_rho);
        let e = n.state(0.2 * (1.0 + 1e-12), 0.6).unwrap();
        assert!((e.rho - pre_edge).abs() < 1e-9 * pre_edge);
        assert_eq!((e.v, e.u, e.p), (-1.0, 0.0, 0.0));
        let f = n.state(0.3, 0.6).unwrap();
        assert!((f.rho - pre_03).abs() < 1e-12 * pre_03);
        assert_eq!(n.state(0.0, 0.0).unwrap().rho, 1.0);
    }
    assert!(NohSolution::new(Geometry::Planar, 1.0, 1.0, 1.0).is_err());
    let n = NohSolution::new(Geometry::Planar, G53, 1.0, 1.0).unwrap();
    assert!(n.state(-0.1, 0.6).is_err());
    assert!(n.state(0.1, -0.6).is_err());
}

/// Noh: the shock satisfies the Rankine–Hugoniot conditions in the shock frame
/// (independent of the closed form's ρ expression) in every geometry.
#[test]
fn noh_shock_jump_conditions() {
    for geo in [Geometry::Planar, Geometry::Cylindrical, Geometry::Spherical] {
        let (g, v0, t) = (1.4, 2.0, 0.5);
        let n = NohSolution::new(geo, g, 1.5, v0).unwrap();
        let rs = n.shock_radius(t).unwrap();
        let s = rs / t; // shock speed (constant)
        let a = n.state(rs * (1.0 + 1e-13), t).unwrap();
        let b = n.state(rs * (1.0 - 1e-13), t).unwrap();
        let m = |q: sph_analysis::NohState| q.rho * (q.v - s);
        assert!((m(a) - m(b)).abs() < 1e-9 * m(a).abs());
        let mom = |q: sph_analysis::NohState| q.rho * (q.v - s).powi(2) + q.p;
        assert!((mom(a) - mom(b)).abs() < 1e-9 * mom(a).abs());
        let en = |q: sph_analysis::NohState| q.u + q.p / q.rho + 0.5 * (q.v - s).powi(2);
        assert!((en(a) - en(b)).abs() < 1e-9 * en(a).abs());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The normalised profile is monotone increasing in λ for v and ρ and bounded by its
    /// shock values, for any γ of the standard branch.
    #[test]
    fn sedov_profiles_are_monotone(g in 1.05f64..1.95, geo in 0usize..3, l1 in 0.0f64..1.0, l2 in 0.0f64..1.0) {
        let geo = [Geometry::Planar, Geometry::Cylindrical, Geometry::Spherical][geo];
        let (a, b) = if l1 <= l2 { (l1, l2) } else { (l2, l1) };
        let pa = sedov_normalized_profile(geo, g, a).unwrap();
        let pb = sedov_normalized_profile(geo, g, b).unwrap();
        prop_assert!(pa.v <= pb.v + 1e-13);
        prop_assert!(pa.rho <= pb.rho + 1e-13);
        prop_assert!(pb.v <= 1.0 + 1e-12 && pb.rho <= 1.0 + 1e-12);
        prop_assert!(pa.p > 0.0 && pb.p <= 1.0 + 1e-12);
    }
}

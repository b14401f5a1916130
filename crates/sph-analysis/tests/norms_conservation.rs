//! Error norms, binning, shock location and conservation diagnostics.

use proptest::prelude::*;
use sph_analysis::{
    AnalysisError, AngularMomentum, ConservationReport, GasState, Geometry, NohSolution, Upstream,
    cell_widths, first_crossing, integral_norms, mean_norms, ordered_sum, peak, radial_bins,
    radial_component, solve, spheral_gridpnorm,
};
use sph_core::{MaterialId, ParticleInit, Particles, Vector};

#[test]
fn mean_norms_hand_values() {
    let x = [0.0, 1.0, 2.0, 3.0];
    let c = [1.0, -2.0, 3.0, -4.0];
    let z = [0.0; 4];
    let n = mean_norms(&x, &c, &z, 0.5, 2.5).unwrap();
    assert_eq!(n.count, 2);
    assert_eq!(n.l1, 2.5);
    assert_eq!(n.l2, (13.0f64 / 2.0).sqrt());
    assert_eq!(n.linf, 3.0);
}

#[test]
fn cells_and_integral_norms_hand_values() {
    // Unsorted input; sorted x = 0, 1, 3 → cells [0, .5], [.5, 2], [2, 3].
    let x = [3.0, 0.0, 1.0];
    assert_eq!(cell_widths(&x, -10.0, 10.0), vec![1.0, 0.5, 1.5]);
    // Clipped to [0.25, 2.5]: the sample at 3 lies outside but owns [2, 2.5] of the window.
    assert_eq!(cell_widths(&x, 0.25, 2.5), vec![0.5, 0.25, 1.5]);
    let err = [3.0, 1.0, -2.0];
    let z = [0.0; 3];
    let n = integral_norms(&x, &err, &z, 0.25, 2.5).unwrap();
    assert_eq!(n.l1, 0.5 * 3.0 + 0.25 * 1.0 + 1.5 * 2.0);
    assert_eq!(n.l2, (0.5f64 * 9.0 + 0.25 * 1.0 + 1.5 * 4.0).sqrt());
    // L∞ only over samples inside the window (x = 1 → |−2|, x = 0 and 3 are outside).
    assert_eq!(n.linf, 2.0);
    assert_eq!(n.count, 1);
    // Spheral's gridpnorm normalises by Σw = 2.25 and squares the weight in L2.
    let s = spheral_gridpnorm(&x, &err, &z, 0.25, 2.5).unwrap();
    assert!((s.l1 - n.l1 / 2.25).abs() < 1e-15);
    let l2 =
        ((0.5f64 * 3.0).powi(2) + 0.25f64.powi(2) + (1.5f64 * 2.0).powi(2)).sqrt() / 2.25f64.sqrt();
    assert!((s.l2 - l2).abs() < 1e-15);
    assert_eq!(s.linf, 2.0);
}

#[test]
fn integral_norm_converges_to_the_integral() {
    // ∫₀^π |sin x| dx = 2 and ∫₀^π sin² x dx = π/2, sampled on a stretched grid.
    let n = 20_000;
    let x: Vec<f64> = (0..=n)
        .map(|i| {
            let s = i as f64 / n as f64;
            std::f64::consts::PI * s * s
        })
        .collect();
    let y: Vec<f64> = x.iter().map(|v| v.sin()).collect();
    let z = vec![0.0; x.len()];
    let q = integral_norms(&x, &y, &z, 0.0, std::f64::consts::PI).unwrap();
    // Piecewise-constant cells: O(Δx²) error in the interior, ~1e-7 here.
    assert!((q.l1 - 2.0).abs() < 1e-6, "{}", q.l1);
    assert!((q.l2 - (std::f64::consts::PI / 2.0).sqrt()).abs() < 1e-6);
}

#[test]
fn norm_errors() {
    let x = [0.0, 1.0];
    let v = [0.0, 1.0];
    assert!(matches!(
        mean_norms(&x, &v, &v, 2.0, 3.0),
        Err(AnalysisError::EmptyWindow { .. })
    ));
    assert!(matches!(
        integral_norms(&x, &v, &[0.0], 0.0, 1.0),
        Err(AnalysisError::LengthMismatch {
            name: "exact",
            expected: 2,
            found: 1
        })
    ));
    assert!(matches!(
        spheral_gridpnorm(&x, &[1.0], &v, 0.0, 1.0),
        Err(AnalysisError::LengthMismatch {
            name: "computed",
            ..
        })
    ));
    assert!(matches!(
        mean_norms(&x, &v, &v, 1.0, 0.0),
        Err(AnalysisError::InvalidParameter { name: "b", .. })
    ));
    assert!(matches!(
        mean_norms(&x, &[f64::NAN, 0.0], &v, 0.0, 1.0),
        Err(AnalysisError::InvalidParameter {
            name: "computed",
            ..
        })
    ));
    assert!(mean_norms(&[], &[], &[], 0.0, 1.0).is_err());
}

fn sod_profile(n: usize) -> (Vec<f64>, Vec<f64>) {
    let l = GasState::ideal(1.0, 0.0, 1.0, 1.4).unwrap();
    let r = GasState::ideal(0.125, 0.0, 0.1, 1.4).unwrap();
    let s = solve(&l, &r).unwrap();
    let x: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) / n as f64).collect();
    let rho = x
        .iter()
        .map(|&x| s.sample_at(x, 0.5, 0.2).unwrap().rho)
        .collect();
    (x, rho)
}

#[test]
fn shock_position_from_upstream() {
    // Sod at t = 0.2: the ρ = 0.1953 crossing searched from the right is the shock at
    // 0.85043 (validation.md §1.4), within one sample spacing.
    let (x, mut rho) = sod_profile(400);
    let xs = first_crossing(&x, &rho, 0.1953, Upstream::HighX).unwrap();
    assert!((xs - 0.85043).abs() < 1.0 / 400.0, "{xs}");
    // Add a spurious dip below the level behind the shock: the upstream search ignores it,
    // while a downstream search from x = 0 would stop at the dip.
    for (xi, r) in x.iter().zip(rho.iter_mut()) {
        if (0.78..0.79).contains(xi) {
            *r = 0.15;
        }
    }
    let xs2 = first_crossing(&x, &rho, 0.1953, Upstream::HighX).unwrap();
    assert_eq!(xs, xs2);
    let xl = first_crossing(&x, &rho, 0.1953, Upstream::LowX).unwrap();
    assert!(xl < 0.79);
    // Noh planar, shock at 0.2 for t = 0.6: ρ = 2.5 crossing from outside.
    let noh = NohSolution::new(Geometry::Planar, 5.0 / 3.0, 1.0, 1.0).unwrap();
    let xn: Vec<f64> = (0..100).map(|i| (i as f64 + 0.5) / 100.0).collect();
    let rn: Vec<f64> = xn.iter().map(|&r| noh.state(r, 0.6).unwrap().rho).collect();
    let s = first_crossing(&xn, &rn, 2.5, Upstream::HighX).unwrap();
    assert!((s - 0.2).abs() <= 0.01);
    assert!(matches!(
        first_crossing(&xn, &rn, 10.0, Upstream::HighX),
        Err(AnalysisError::NoCrossing { .. })
    ));
    assert!(first_crossing(&xn, &rn[1..], 2.5, Upstream::HighX).is_err());
    let (px, py) = peak(&[0.0, 1.0, 2.0], &[1.0, 3.0, 2.0]).unwrap();
    assert_eq!((px, py), (1.0, 3.0));
    assert!(peak(&[], &[]).is_err());
}

#[test]
fn radial_binning() {
    // 2-D: 8 points at radius 0.7 (value 1) and 8 at radius 1.7 (value 3) around (1, 1),
    // plus one at radius 5 that lies beyond r_max.
    let c = Vector::<2>::new(1.0, 1.0);
    let mut pos = Vec::new();
    let mut val = Vec::new();
    for k in 0..8 {
        let a = k as f64 * std::f64::consts::FRAC_PI_4;
        pos.push(c + 0.7 * Vector::<2>::new(a.cos(), a.sin()));
        val.push(1.0);
        pos.push(c + 1.7 * Vector::<2>::new(a.cos(), a.sin()));
        val.push(3.0 + if k % 2 == 0 { 0.5 } else { -0.5 });
    }
    pos.push(c + Vector::<2>::new(5.0, 0.0));
    val.push(100.0);
    let bins = radial_bins(&pos, &val, &c, 2.0, 4).unwrap();
    assert_eq!(bins.len(), 4);
    assert_eq!(
        bins.iter().map(|b| b.count).collect::<Vec<_>>(),
        vec![0, 8, 0, 8]
    );
    assert_eq!(bins[0].mean, None);
    assert!((bins[1].mean.unwrap() - 1.0).abs() < 1e-15);
    assert!((bins[3].mean.unwrap() - 3.0).abs() < 1e-15);
    assert!((bins[3].r_mean.unwrap() - 1.7).abs() < 1e-14);
    assert_eq!((bins[2].r_min, bins[2].r_max), (1.0, 1.5));
    assert!(radial_bins(&pos, &val[1..], &c, 2.0, 4).is_err());
    assert!(radial_bins(&pos, &val, &c, 2.0, 0).is_err());
    assert!(radial_bins(&pos, &val, &c, -1.0, 3).is_err());

    // 3-D radial velocity of a radially outflowing field v = 2 r̂ is 2 (0 at the centre).
    let p3 = vec![
        Vector::<3>::new(1.0, 2.0, 2.0),
        Vector::<3>::zeros(),
        Vector::<3>::new(0.0, -3.0, 0.0),
    ];
    let v3: Vec<Vector<3>> = p3
        .iter()
        .map(|p| {
            if p.norm() > 0.0 {
                2.0 * p / p.norm()
            } else {
                Vector::<3>::new(1.0, 0.0, 0.0)
            }
        })
        .collect();
    let vr = radial_component(&p3, &v3, &Vector::<3>::zeros()).unwrap();
    assert!((vr[0] - 2.0).abs() < 1e-15 && vr[1] == 0.0 && (vr[2] - 2.0).abs() < 1e-15);
}

fn particle<const D: usize>(pos: Vector<D>, vel: Vector<D>, mass: f64, u: f64) -> ParticleInit<D> {
    ParticleInit {
        pos,
        vel,
        mass,
        rho: 1.0,
        u,
        h: 1.0,
        material: MaterialId(0),
    }
}

#[test]
fn conservation_hand_values_2d() {
    let mut p = Particles::<2>::new();
    p.push(particle(
        Vector::<2>::new(1.0, 0.0),
        Vector::<2>::new(0.0, 1.0),
        1.0,
        1.0,
    ));
    p.push(particle(
        Vector::<2>::new(0.0, 2.0),
        Vector::<2>::new(-1.0, 0.0),
        2.0,
        2.0,
    ));
    p.push(particle(
        Vector::<2>::new(-1.0, -1.0),
        Vector::<2>::new(2.0, 0.0),
        3.0,
        3.0,
    ));
    let r = ConservationReport::from_particles(&p);
    assert_eq!(r.count, 3);
    assert_eq!(r.mass, 6.0);
    assert_eq!(r.momentum, Vector::<2>::new(4.0, 1.0));
    assert_eq!(r.kinetic_energy, 7.5);
    assert_eq!(r.internal_energy, 14.0);
    assert_eq!(r.total_energy, 21.5);
    // L_z = 1·(1·1) + 2·(0·0 − 2·(−1)) + 3·((−1)·0 − (−1)·2) = 1 + 4 + 6.
    assert_eq!(r.angular_momentum, AngularMomentum::Scalar(11.0));
    assert_eq!(r.momentum_scale, 9.0);
    assert!((r.angular_momentum_scale - (5.0 + 6.0 * 2f64.sqrt())).abs() < 1e-14);

    let d = r.drift(&r);
    assert_eq!(
        (d.mass, d.momentum, d.energy, d.angular_momentum),
        (0.0, 0.0, 0.0, 0.0)
    );

    // Speed particle 0 up to v = (0, 2): ΔP = (0, 1), ΔKE = 1.5, ΔL = 1.
    p.vel_mut()[0] = Vector::<2>::new(0.0, 2.0);
    let r2 = ConservationReport::from_particles(&p);
    let d = r2.drift(&r);
    assert_eq!(d.mass, 0.0);
    assert_eq!(d.momentum, 1.0 / 9.0);
    assert_eq!(d.energy, 1.5 / 21.5);
    assert!((d.angular_momentum - 1.0 / (5.0 + 6.0 * 2f64.sqrt())).abs() < 1e-15);
}

#[test]
fn conservation_hand_values_1d_3d() {
    let r = ConservationReport::<3>::from_fields(
        &[
            Vector::<3>::new(1.0, 0.0, 0.0),
            Vector::<3>::new(0.0, 0.0, 1.0),
        ],
        &[
            Vector::<3>::new(0.0, 1.0, 0.0),
            Vector::<3>::new(1.0, 0.0, 0.0),
        ],
        &[2.0, 1.0],
        &[0.0, 0.0],
    )
    .unwrap();
    // 2·x̂×ŷ + 1·ẑ×x̂ = (0, 1, 2).
    assert_eq!(r.angular_momentum, AngularMomentum::Vector([0.0, 1.0, 2.0]));
    assert_eq!(r.kinetic_energy, 1.5);
    let r1 = ConservationReport::<1>::from_fields(
        &[Vector::<1>::new(1.0)],
        &[Vector::<1>::new(-3.0)],
        &[2.0],
        &[1.0],
    )
    .unwrap();
    assert_eq!(r1.angular_momentum, AngularMomentum::None);
    assert_eq!(r1.momentum[0], -6.0);
    assert_eq!(r1.total_energy, 9.0 + 2.0);
    assert_eq!(r1.drift(&r1).angular_momentum, 0.0);
    assert!(matches!(
        ConservationReport::<1>::from_fields(&[Vector::<1>::new(1.0)], &[], &[2.0], &[1.0]),
        Err(AnalysisError::LengthMismatch { name: "vel", .. })
    ));
    // A state at rest has zero momentum scale: the drift falls back to the absolute value.
    let rest = ConservationReport::<1>::from_fields(
        &[Vector::<1>::new(1.0)],
        &[Vector::<1>::new(0.0)],
        &[2.0],
        &[1.0],
    )
    .unwrap();
    assert_eq!(r1.drift(&rest).momentum, 6.0);
}

/// Deterministic pseudo-random values spanning many magnitudes (a fixed LCG).
fn mixed(n: usize) -> Vec<f64> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let m = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let e = ((s >> 3) % 24) as i32 - 12;
            m * 10f64.powi(e)
        })
        .collect()
}

#[test]
fn sums_are_bitwise_independent_of_thread_count() {
    let v = mixed(50_000);
    let sums: Vec<u64> = [1, 2, 4]
        .iter()
        .map(|&t| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap();
            pool.install(|| ordered_sum(&v)).to_bits()
        })
        .collect();
    assert!(sums.iter().all(|&s| s == sums[0]), "{sums:?}");

    let n = 10_000;
    let m = mixed(4 * n);
    let pos: Vec<Vector<3>> = (0..n)
        .map(|i| Vector::<3>::new(m[i], m[n + i], m[2 * n + i]))
        .collect();
    let vel: Vec<Vector<3>> = (0..n)
        .map(|i| Vector::<3>::new(m[3 * n + i], m[i], -m[n + i]))
        .collect();
    let mass: Vec<f64> = (0..n).map(|i| 1.0 + m[2 * n + i].abs()).collect();
    let u: Vec<f64> = (0..n).map(|i| m[3 * n + i].abs()).collect();
    let reports: Vec<_> = [1, 3]
        .iter()
        .map(|&t| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap();
            pool.install(|| ConservationReport::from_fields(&pos, &vel, &mass, &u).unwrap())
        })
        .collect();
    let bits = |r: &ConservationReport<3>| {
        let AngularMomentum::Vector(l) = r.angular_momentum else {
            unreachable!()
        };
        [
            r.mass,
            r.momentum[0],
            r.momentum[1],
            r.momentum[2],
            r.total_energy,
            l[0],
            l[1],
            l[2],
        ]
        .map(f64::to_bits)
    };
    assert_eq!(bits(&reports[0]), bits(&reports[1]));
}

#[test]
fn compensated_sum_recovers_cancellation() {
    // Naive left-to-right summation loses the first 1 (ulp(1e16) = 2) and gives 1; the
    // exact sum is 2.
    let v = [1e16, 1.0, -1e16, 1.0];
    assert_eq!(v.iter().sum::<f64>(), 1.0);
    assert_eq!(ordered_sum(&v), 2.0);
    assert_eq!(ordered_sum(&[]), 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Integer-valued f64 (exact in binary) sum exactly, in any chunking.
    #[test]
    fn ordered_sum_is_exact_on_integers(v in prop::collection::vec(-1_000_000i64..1_000_000, 0..10_000)) {
        let f: Vec<f64> = v.iter().map(|&x| x as f64).collect();
        prop_assert_eq!(ordered_sum(&f), v.iter().sum::<i64>() as f64);
    }

    /// Cells tile the part of [a, b] covered by the samples; a constant error c gives
    /// L1 = |c| × that length; mean norms obey L1 ≤ L2 ≤ L∞.
    #[test]
    fn norm_contracts(
        mut x in prop::collection::vec(-10.0f64..10.0, 2..200),
        e in prop::collection::vec(-5.0f64..5.0, 200),
        c in -3.0f64..3.0,
        a in -12.0f64..0.0,
        len in 0.5f64..15.0,
    ) {
        let b = a + len;
        x.sort_by(f64::total_cmp);
        let covered = (b.min(x[x.len() - 1]) - a.max(x[0])).max(0.0);
        let w = cell_widths(&x, a, b);
        prop_assert!(w.iter().all(|&w| w >= 0.0));
        prop_assert!((w.iter().sum::<f64>() - covered).abs() < 1e-9);
        let z = vec![0.0; x.len()];
        let cc = vec![c; x.len()];
        let err: Vec<f64> = e[..x.len()].to_vec();
        match integral_norms(&x, &cc, &z, a, b) {
            Ok(n) => {
                prop_assert!((n.l1 - c.abs() * covered).abs() < 1e-9);
                let m = mean_norms(&x, &err, &z, a, b).unwrap();
                prop_assert!(m.l1 <= m.l2 * (1.0 + 1e-12) && m.l2 <= m.linf * (1.0 + 1e-12));
            }
            Err(AnalysisError::EmptyWindow { .. }) => {
                prop_assert!(!x.iter().any(|&v| v >= a && v <= b));
            }
            Err(other) => prop_assert!(false, "{other}"),
        }
    }
}

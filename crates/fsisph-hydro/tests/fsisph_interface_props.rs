//! Property tests of the interface traits (InterfaceState, InterfaceCondition).

use fsisph_hydro::{
    AcousticHllc, ConditionKind, InterfaceCondition, InterfaceMethod, InterfacePair,
    InterfaceState, ModulusWeighted, NoSlip, SideStress, Slip,
};
use proptest::prelude::*;
use sph_core::{SymTensor, Vector};

fn pair() -> impl Strategy<Value = InterfacePair<2>> {
    (
        (0.0f64..std::f64::consts::TAU),
        prop::array::uniform4(-100.0f64..100.0),
        prop::array::uniform2(1e-2f64..1e4),
        prop::array::uniform2(1e-6f64..1.0),
        prop::array::uniform2(1e3f64..1e11),
        prop::array::uniform2(0.0f64..1e10),
        prop::array::uniform2(1e-3f64..1e3),
        prop::array::uniform2(-1e6f64..1e9),
    )
        .prop_map(|(th, v, rho, vol, k, g, gw, p)| InterfacePair {
            r_hat: Vector::<2>::new(th.cos(), th.sin()),
            v_i: Vector::<2>::new(v[0], v[1]),
            v_j: Vector::<2>::new(v[2], v[3]),
            rho_i: rho[0],
            rho_j: rho[1],
            vol_i: vol[0],
            vol_j: vol[1],
            modulus_i: k[0] + 4.0 / 3.0 * g[0],
            modulus_j: k[1] + 4.0 / 3.0 * g[1],
            shear_i: g[0],
            shear_j: g[1],
            grad_i: gw[0],
            grad_j: gw[1],
            p_i: p[0],
            p_j: p[1],
        })
}

fn states() -> Vec<InterfaceMethod> {
    vec![
        InterfaceMethod::Modulus {
            volume_gradient_weights: true,
        },
        InterfaceMethod::Modulus {
            volume_gradient_weights: false,
        },
        InterfaceMethod::Hllc,
        InterfaceMethod::None,
    ]
}

fn bits(v: &Vector<2>) -> [u64; 2] {
    [v.x.to_bits(), v.y.to_bits()]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Identical materials and geometry, equal pressures: the state is the mean velocity, so
    /// no-slip gives both particles the mean and slip keeps each tangential part but shares
    /// the mean normal component (relative tolerance 1e-12: a few roundings of O(|v|) terms).
    #[test]
    fn identical_materials_give_the_mean_velocity(p in pair()) {
        let q = InterfacePair { rho_j: p.rho_i, vol_j: p.vol_i, modulus_j: p.modulus_i,
            shear_j: p.shear_i, grad_j: p.grad_i, p_j: p.p_i, ..p };
        let mean = (q.v_i + q.v_j) * 0.5;
        let tol = 1e-12 * (1.0 + q.v_i.norm() + q.v_j.norm());
        for m in states() {
            let s = m.state(&q);
            let (a, b) = NoSlip.velocities(&q, &s);
            prop_assert!((a - mean).norm() < tol && (b - mean).norm() < tol, "{m:?}");
            let (a, b) = Slip.velocities(&q, &s);
            prop_assert!((a.dot(&q.r_hat) - mean.dot(&q.r_hat)).abs() < tol);
            prop_assert!((b.dot(&q.r_hat) - mean.dot(&q.r_hat)).abs() < tol);
            let own = |v: Vector<2>| v - q.r_hat * v.dot(&q.r_hat);
            prop_assert!((own(a) - own(q.v_i)).norm() < tol);
            prop_assert!((own(b) - own(q.v_j)).norm() < tol);
        }
    }

    /// The modulus-weighted state is a convex combination: u* between u_i and u_j, each
    /// tangential component between the particles' (up to 1e-12 relative round-off).
    #[test]
    fn modulus_state_lies_between_the_velocities(p in pair(), w in any::<bool>()) {
        let s = ModulusWeighted { volume_gradient_weights: w }.state(&p);
        let (ui, uj) = p.normal_components();
        let tol = 1e-12 * (1.0 + p.v_i.norm() + p.v_j.norm());
        prop_assert!(s.normal >= ui.min(uj) - tol && s.normal <= ui.max(uj) + tol);
        let wi = p.v_i - p.r_hat * ui;
        let wj = p.v_j - p.r_hat * uj;
        for a in 0..2 {
            prop_assert!(s.tangential[a] >= wi[a].min(wj[a]) - tol);
            prop_assert!(s.tangential[a] <= wi[a].max(wj[a]) + tol);
        }
    }

    /// Exchanging i and j: the state's normal component changes sign and the tangential part
    /// is unchanged, the two interface velocities swap and the stress is the same — bitwise,
    /// which is what makes the FSISPH pair forces exactly antisymmetric.
    #[test]
    fn interface_model_is_symmetric_bitwise(p in pair(), s_i in prop::array::uniform3(-1e8f64..1e8),
                                            s_j in prop::array::uniform3(-1e8f64..1e8)) {
        let q = p.swapped();
        for m in states() {
            let a = m.state(&p);
            let b = m.state(&q);
            prop_assert_eq!(a.normal.to_bits(), (-b.normal).to_bits(), "{:?}", m);
            prop_assert_eq!(bits(&a.tangential), bits(&b.tangential));
            for c in [ConditionKind::Slip, ConditionKind::NoSlip] {
                let (vi, vj) = c.velocities(&p, &a);
                let (wj, wi) = c.velocities(&q, &b);
                prop_assert_eq!(bits(&vi), bits(&wi));
                prop_assert_eq!(bits(&vj), bits(&wj));
            }
        }
        let st = |s: [f64; 3]| {
            let mut t = SymTensor::<2>::zeros();
            t.set(0, 0, s[0]);
            t.set(1, 1, s[1]);
            t.set(0, 1, s[2]);
            t
        };
        let si = SideStress { p: p.p_i, s: Some(st(s_i)) };
        let sj = SideStress { p: p.p_j, s: Some(st(s_j)) };
        let (ni, nj) = (p.r_hat, -p.r_hat);
        for c in [ConditionKind::Slip, ConditionKind::NoSlip] {
            let a = c.stress(&p, &si, &sj, &ni, &nj);
            let b = c.stress(&q, &sj, &si, &nj, &ni);
            prop_assert_eq!(a.p.to_bits(), b.p.to_bits());
            prop_assert_eq!(a.s.map(|t| t.as_tensor().map(f64::to_bits)), b.s.map(|t| t.as_tensor().map(f64::to_bits)));
        }
    }
}

/// HLLC: a higher pressure on j's side pushes the contact towards i (along +r̂), by the
/// acoustic amount ΔP/(C_i + C_j).
#[test]
fn hllc_pressure_jump_moves_the_contact_away_from_the_high_pressure() {
    let p = InterfacePair::<1> {
        r_hat: Vector::<1>::new(1.0),
        v_i: Vector::<1>::zeros(),
        v_j: Vector::<1>::zeros(),
        rho_i: 1.0,
        rho_j: 1.0,
        vol_i: 1.0,
        vol_j: 1.0,
        modulus_i: 1.0,
        modulus_j: 1.0,
        shear_i: 0.0,
        shear_j: 0.0,
        grad_i: 1.0,
        grad_j: 1.0,
        p_i: 0.0,
        p_j: 2.0,
    };
    let s = AcousticHllc.state(&p);
    // C = √(ρK) = 1 each (+ε): u* = 2/2 = 1.
    assert!((s.normal - 1.0).abs() < 1e-12);
}

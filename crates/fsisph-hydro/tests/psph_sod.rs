//! PSPH on Sod and planar Noh (validation.md §1.4, §3.2–3.4), and the rejection of non-ideal
//! equations of state.

mod fsisph_support;
use fsisph_support::*;

#[test]
fn psph_sod_meets_the_l1_gates() {
    let r = run_sod(Form::Psph, 400);
    eprintln!(
        "PSPH Sod N_L=400: L1 rho {:.5} P {:.5} v {:.5} dE/E {:.2e}",
        r.l1_rho, r.l1_p, r.l1_v, r.energy_drift
    );
    // The gates of tests/sod.rs (validation.md §1.4: ≈1.5× an independent classic SPH).
    assert!(r.l1_rho < 0.0075, "L1(rho) = {}", r.l1_rho);
    assert!(r.l1_p < 0.008, "L1(P) = {}", r.l1_p);
    assert!(r.l1_v < 0.016, "L1(v) = {}", r.l1_v);
    // Walls are mirror ghosts (no work), compatible energy: drift at round-off level.
    assert!(r.energy_drift < 1e-10, "dE/E = {}", r.energy_drift);
}

#[test]
fn psph_rejects_a_stiffened_gas_by_name() {
    use fsisph_hydro::HydroError;
    use sph_core::{MaterialId, ParticleInit, Particles, Vector};
    use sph_integrators::{IntegratorConfig, IntegratorError, Simulation};
    use sph_neighbors::{CellList, Domain};
    use std::sync::Arc;
    let mut materials = Materials::new();
    materials
        .add(
            "water",
            Material::fluid(Arc::new(sph_eos::StiffenedGas::new(4.4, 6.6e8).unwrap())),
        )
        .unwrap();
    let mut p = Particles::<1>::new();
    for k in 0..20 {
        p.push(ParticleInit {
            pos: Vector::<1>::new(k as f64 * 0.01),
            vel: Vector::<1>::zeros(),
            mass: 10.0,
            rho: 1000.0,
            u: 1e6,
            h: 0.04,
            material: MaterialId(0),
        });
    }
    let f = AnyForm::<1>::new(Form::Psph, 4.0, viscosity(4.0));
    let mut sim = Simulation::new(
        p,
        materials,
        Domain::open(),
        f,
        CellList::default(),
        IntegratorConfig::default(),
    )
    .unwrap();
    match sim.initialize() {
        Err(IntegratorError::Hydro {
            source:
                HydroError::UnsupportedMaterial {
                    formulation,
                    material,
                    ..
                },
            ..
        }) => {
            assert_eq!(formulation, "psph");
            assert_eq!(material, "water");
        }
        other => panic!("expected UnsupportedMaterial, got {other:?}"),
    }
}

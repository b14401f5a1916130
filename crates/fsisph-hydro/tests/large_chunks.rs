//! Systems of 65 536 real particles and more get larger symmetric chunks (2048 particles
//! from 65 536, 4096 from 131 072; the sizes themselves are checked by the unit test
//! `engine::tests::chunks_are_a_function_of_the_particle_count`), and the force-loop pieces
//! hold whole chunks of them. This runs all three formulations on a 256² box (chunks of 2048)
//! and a 363² box (131 769 particles, chunks of 4096) at 1 and 3 threads: the states are
//! bitwise the same, so the chunk size follows the particle count and not the thread count,
//! and the compatible update still conserves total energy to round-off. (Below 65 536
//! particles, every other test of the workspace runs with chunks of 1024, as before.)

mod fsisph_support;
use fsisph_support::*;
use sph_core::Vector;
use sph_integrators::{IntegratorConfig, Simulation};
use sph_neighbors::{CellList, Domain};

/// A periodic n² box of gas (two materials, so FSISPH's interface terms run), jittered,
/// with a shearing and compressing velocity field.
fn scene(form: Form, n: usize) -> Sim<2> {
    let mut materials = Materials::new();
    materials.add("light", gas(1.4)).unwrap();
    materials.add("dense", gas(1.4)).unwrap();
    let tau = std::f64::consts::TAU;
    let p = jittered_box(n, 1.5, |x| {
        let dense = (x.y - 0.5).abs() < 0.25;
        let rho = if dense { 2.0 } else { 1.0 };
        let vel = Vector::<2>::new(
            0.2 * (tau * x.y).sin() + 0.1 * (tau * x.x).cos(),
            0.2 * (tau * x.x).sin(),
        );
        (vel, rho, 1.0 / (0.4 * rho), dense as u16)
    });
    let domain = Domain::periodic(Vector::<2>::zeros(), Vector::<2>::new(1.0, 1.0));
    let f = AnyForm::new(form, 1.5, viscosity(1.5));
    Simulation::new(
        p,
        materials,
        domain,
        f,
        CellList::default(),
        IntegratorConfig::default(),
    )
    .unwrap()
}

#[test]
fn large_chunks_give_the_same_bits_at_any_thread_count() {
    // (side, real particles): chunks of 2048 and of 4096.
    for (side, n_real) in [(256, 65_536), (363, 131_769)] {
        for form in [Form::Sph, Form::Psph, Form::FsisphHllc] {
            let label = format!("{} at {side}²", form.label());
            let mut states = Vec::new();
            for threads in [1, 3] {
                let pool = pool(threads);
                let mut sim = scene(form, side);
                assert_eq!(sim.n_real(), n_real);
                let (e0, e1) = pool.install(|| {
                    sim.initialize().unwrap();
                    let e0 = sim.total_energy();
                    for _ in 0..2 {
                        sim.step(f64::INFINITY).unwrap();
                    }
                    (e0, sim.total_energy())
                });
                // Compatible energy: exact up to the round-off of ~10^5 terms per sum.
                assert!(
                    ((e1 - e0) / e0).abs() < 1e-12,
                    "{label}: energy {e0} -> {e1}"
                );
                states.push(sim.state_bits());
            }
            assert!(states[0] == states[1], "{label}: 1 and 3 threads differ");
        }
    }
}

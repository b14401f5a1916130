//! Inflow, outflow and frozen particles: a uniform stream through an open 1-D channel must
//! stay uniform, the particle count must stay bounded, and a frozen wall must not move.

mod common;
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_integrators::{Inflow, IntegratorConfig, Outflow, Simulation, WallSide};
use sph_neighbors::{CellList, Domain};

#[test]
fn a_uniform_stream_passes_through_unchanged() {
    let gamma = 1.4;
    let dx = 0.01;
    let n_per_h = 4.0;
    let (rho, p0, speed) = (1.0, 1.0, 1.0);
    let u = p0 / ((gamma - 1.0) * rho);
    let support: f64 = n_per_h * dx;
    let mut parts = Particles::<1>::new();
    let n = (1.0 / dx) as usize;
    // The channel plus the outflow buffer beyond x = 1 (two supports), so that the particles
    // leaving have full support from the start and no free surface sends a rarefaction in.
    let n_fill = n + (2.0 * support / dx).round() as usize;
    for k in 0..n_fill {
        parts.push(ParticleInit {
            pos: Vector::<1>::new((k as f64 + 0.5) * dx),
            vel: Vector::<1>::new(speed),
            mass: rho * dx,
            rho,
            u,
            h: n_per_h * dx,
            material: MaterialId(0),
        });
    }
    let mut sim = Simulation::new(
        parts,
        common::gas(gamma),
        Domain::open(),
        common::sph::<1>(n_per_h),
        CellList::default(),
        IntegratorConfig::default(),
    )
    .unwrap();
    sim.add_inflow(Inflow {
        axis: 0,
        position: 0.0,
        side: WallSide::Lower,
        // Two supports: the buffer particles that act on the interior have full support
        // themselves.
        buffer: 2.0 * support,
        spacing: dx,
        layer: vec![Vector::<1>::zeros()],
        rho,
        u,
        speed,
        mass: rho * dx,
        h: n_per_h * dx,
        material: MaterialId(0),
        upstream: 0.0,
    });
    sim.add_outflow(Outflow {
        axis: 0,
        position: 1.0,
        side: WallSide::Upper,
        buffer: 2.0 * support,
    });
    let t_end = 2.0; // the channel is flushed twice
    let mut max_count = 0;
    let mut steps = 0;
    while sim.time() < t_end {
        sim.step(t_end).unwrap();
        max_count = max_count.max(sim.n_real());
        steps += 1;
    }
    let p = sim.real_particles();
    let thermo = sim.output_thermo().unwrap();
    let mut worst_rho = 0.0f64;
    let mut worst_v = 0.0f64;
    let mut worst_p = 0.0f64;
    for i in 0..p.len() {
        let x = p.pos()[i].x;
        // The interior away from the two open ends (one support radius each).
        if x > support && x < 1.0 - support {
            worst_rho = worst_rho.max((p.rho()[i] / rho - 1.0).abs());
            worst_v = worst_v.max((p.vel()[i].x / speed - 1.0).abs());
            worst_p = worst_p.max((thermo.pressure[i] / p0 - 1.0).abs());
        }
    }
    eprintln!(
        "{steps} steps: max particles {max_count}, final {}, worst |drho| {worst_rho:.2e}, |dv| {worst_v:.2e}, |dP| {worst_p:.2e}",
        p.len()
    );
    // Every interior particle entered through the inflow after t = 1: a uniform stream must
    // arrive uniform (measured: 1.3e-4 in ρ). 1 % is the gate; a buffer of one support
    // instead of two gives 6 %, and an empty outflow buffer at t = 0 gives 23 % (tested while
    // developing: both fail).
    assert!(worst_rho < 0.01 && worst_v < 0.01 && worst_p < 0.01);
    // Particle count bounded: domain + inflow buffer + outflow buffer (+ one layer each).
    assert!(
        max_count <= n_fill + 2 * (support / dx) as usize + 4,
        "{max_count}"
    );
    assert!(
        p.pos()
            .iter()
            .all(|x| x.x > -2.0 * support - 2.0 * dx && x.x < 1.0 + 2.0 * support + 2.0 * dx)
    );
}

#[test]
fn frozen_particles_do_not_move_but_push() {
    // A frozen slab at x in [0, 0.1] next to gas at rest at higher pressure: the slab stays
    // exactly where it is and the gas next to it does not pass through it.
    let gamma = 1.4;
    let dx = 0.01;
    let n_per_h = 4.0;
    let mut materials = common::gas(gamma);
    materials
        .add(
            "wall",
            fsisph_hydro::Material::fluid(std::sync::Arc::new(
                sph_eos::GammaLawGas::new(gamma).unwrap(),
            )),
        )
        .unwrap();
    let mut parts = Particles::<1>::new();
    for k in 0..60 {
        let x = (k as f64 + 0.5) * dx;
        let wall = x < 0.1;
        parts.push(ParticleInit {
            pos: Vector::<1>::new(x),
            vel: Vector::<1>::new(if wall { 0.0 } else { -0.5 }),
            mass: dx,
            rho: 1.0,
            u: 2.5,
            h: n_per_h * dx,
            material: MaterialId(if wall { 1 } else { 0 }),
        });
    }
    let x0: Vec<f64> = parts.pos().iter().map(|v| v.x).collect();
    let mut sim = Simulation::new(
        parts,
        materials,
        Domain::open(),
        common::sph::<1>(n_per_h),
        CellList::default(),
        IntegratorConfig::default(),
    )
    .unwrap();
    sim.freeze_material(MaterialId(1));
    while sim.time() < 0.2 {
        sim.step(0.2).unwrap();
    }
    let p = sim.real_particles();
    let mut min_gas = f64::INFINITY;
    for i in 0..p.len() {
        if p.material()[i] == MaterialId(1) {
            assert_eq!(p.pos()[i].x.to_bits(), x0[p.id()[i] as usize].to_bits());
            assert_eq!(p.vel()[i].x, 0.0);
        } else {
            min_gas = min_gas.min(p.pos()[i].x);
        }
    }
    // Unimpeded, the first gas particle would have reached x = 0.005; the wall's outermost
    // particle sits at 0.095. SPH lets the gas approach but not pass it.
    eprintln!("closest gas particle: {min_gas:.4}");
    assert!(min_gas > 0.095, "gas reached {min_gas}");
}

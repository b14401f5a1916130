//! Classic SPH's density sum across a material contact: with
//! `SphConfig::own_mass_across_materials` (the reference code's choice, spec §3.1) a
//! neighbour of the other material counts with the particle's own mass, so on an
//! equal-spacing lattice each side keeps its own density up to the contact; the textbook
//! sum smears the jump over a kernel width.

mod fsisph_support;
use fsisph_hydro::{ClassicSph, Formulation, GhostMap, HydroSystem, SphConfig};
use fsisph_support::*;
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_kernels::KernelKind;
use sph_neighbors::{CellList, Domain, NeighborSearch};

/// Densities after one density sum on a periodic 1-D lattice of 200 particles, density 1
/// for x < 0.5 and 10 above (two materials, masses ∝ ρ, equal spacing).
fn summed(own_mass: bool) -> (Vec<f64>, Vec<f64>) {
    let mut materials = Materials::new();
    materials.add("light", gas(1.4)).unwrap();
    materials.add("dense", gas(1.4)).unwrap();
    let n = 200;
    let dx = 1.0 / n as f64;
    let mut p = Particles::<1>::new();
    for k in 0..n {
        let x = (k as f64 + 0.5) * dx;
        let dense = x > 0.5;
        let rho = if dense { 10.0 } else { 1.0 };
        p.push(ParticleInit {
            pos: Vector::<1>::new(x),
            vel: Vector::<1>::zeros(),
            mass: rho * dx,
            rho,
            u: 1.0 / (0.4 * rho),
            h: 4.0 * dx,
            material: MaterialId(dense as u16),
        });
    }
    let domain = Domain::periodic(Vector::<1>::zeros(), Vector::<1>::new(1.0));
    let radii: Vec<f64> = p.h().to_vec();
    let mut nl = CellList::default().build(p.pos(), &radii, &domain).unwrap();
    nl.sort_rows();
    let ghosts = GhostMap::default();
    let sys = HydroSystem {
        particles: &p,
        n_real: p.len(),
        ghosts: &ghosts,
        neighbors: &nl,
        domain: &domain,
        materials: &materials,
    };
    let mut c = SphConfig {
        own_mass_across_materials: own_mass,
        ..SphConfig::default()
    };
    c.smoothing.n_per_h = 4.0;
    let mut f = ClassicSph::new(KernelKind::WendlandC4, viscosity(4.0), c);
    let mut rho = p.rho().to_vec();
    f.pre_step(&sys, &mut rho).unwrap();
    (rho, p.rho().to_vec())
}

#[test]
fn own_mass_keeps_each_side_at_its_density() {
    // 1e-3: the Wendland C4 lattice sum at h = 4Δx reproduces a uniform density to ~1e-5
    // in 1-D; the contact is where the textbook sum is off by ~45 % (half the jump).
    let (own, exact) = summed(true);
    let worst = own
        .iter()
        .zip(&exact)
        .map(|(a, b)| (a / b - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "own-mass sum off by {worst}");
    let (textbook, _) = summed(false);
    let worst_textbook = textbook
        .iter()
        .zip(&exact)
        .map(|(a, b)| (a / b - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(
        worst_textbook > 0.3,
        "textbook sum off by only {worst_textbook}"
    );
}

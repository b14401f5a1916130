//! The neighbour search changes the cost of a run, never its result: a gas whose smoothing
//! lengths spread several times (a rarefied patch) runs bitwise the same with the cell list, the k-d
//! tree and `AutoSearch` (which picks the tree for it). Independent check: the two searches
//! are separate implementations of the same exact pair set (brute-force property tests in
//! sph-neighbors), so any difference here would be a search, not a physics, bug.

mod common;
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_integrators::{IntegratorConfig, Simulation};
use sph_neighbors::{AutoSearch, CellList, Domain, KdTree, NeighborSearch};

/// Periodic unit square at spacing 1/n, except the patch [0.2, 0.7)² where only every 6th
/// particle along each axis is kept, with 36× the mass and 6× the h (the same density), so
/// that the cells sized by the largest h hold far more candidates than pairs: the auto search
/// takes the k-d tree.
fn particles(n: usize) -> Particles<2> {
    let dx = 1.0 / n as f64;
    let mut p = Particles::<2>::new();
    for j in 0..n {
        for i in 0..n {
            let (x, y) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
            let patch = (0.2..0.7).contains(&x) && (0.2..0.7).contains(&y);
            if patch && (i % 6 != 0 || j % 6 != 0) {
                continue;
            }
            let f = if patch { 6.0 } else { 1.0 };
            p.push(ParticleInit {
                pos: Vector::<2>::new(x, y),
                vel: Vector::<2>::new(
                    0.3 * (2.0 * std::f64::consts::PI * y).sin(),
                    0.2 * (2.0 * std::f64::consts::PI * x).cos(),
                ),
                mass: f * f * dx * dx,
                rho: 1.0,
                u: 1.0,
                h: f * 4.0 * dx,
                material: MaterialId(0),
            });
        }
    }
    p
}

fn domain() -> Domain<2> {
    Domain::periodic(Vector::<2>::new(0.0, 0.0), Vector::<2>::new(1.0, 1.0))
}

fn run<S: NeighborSearch<2>>(search: S, steps: usize) -> (Vec<u64>, Vec<f64>) {
    let domain = domain();
    let mut sim = Simulation::new(
        particles(64),
        common::gas(5.0 / 3.0),
        domain,
        common::sph::<2>(4.0),
        search,
        IntegratorConfig::default(),
    )
    .unwrap();
    sim.initialize().unwrap();
    let h0 = sim.real_particles().h().to_vec();
    for _ in 0..steps {
        sim.step(f64::INFINITY).unwrap();
    }
    let p = sim.real_particles();
    let mut bits = Vec::new();
    for i in 0..p.len() {
        bits.extend(p.pos()[i].iter().map(|x| x.to_bits()));
        bits.extend(p.vel()[i].iter().map(|x| x.to_bits()));
        bits.extend([p.rho()[i], p.u()[i], p.h()[i]].map(f64::to_bits));
    }
    (bits, h0)
}

#[test]
fn the_search_changes_the_cost_not_the_result() {
    let (cell, h0) = run(CellList::default(), 30);
    let mut sorted = h0.clone();
    sorted.sort_by(f64::total_cmp);
    eprintln!(
        "h: max/median {:.2}",
        sorted[sorted.len() - 1] / sorted[sorted.len() / 2]
    );
    // The scene is what it claims: the auto search takes the tree for these radii.
    let p0 = particles(64);
    assert!(AutoSearch::default().uses_tree(p0.pos(), &h0, &domain()));
    let h_max = h0.iter().copied().fold(0.0, f64::max);
    let h_min = h0.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(h_max / h_min > 4.0, "h spread {}", h_max / h_min);
    let (tree, _) = run(KdTree::default(), 30);
    let (auto, _) = run(AutoSearch::default(), 30);
    assert!(cell == tree, "cell list and k-d tree runs differ");
    assert!(cell == auto, "cell list and auto-search runs differ");
}

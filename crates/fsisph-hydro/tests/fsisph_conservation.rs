//! Conservation of FSISPH: exact pair antisymmetry (momentum) and the compatible energy split
//! (total energy) for every interface option, in one evaluation and over 1000 steps
//! (validation.md §10.1).

mod fsisph_support;
use fsisph_hydro::{
    DensityUpdate, EnergyPartition, Formulation, Fsisph, FsisphConfig, GhostMap, HydroSystem,
    InterfaceMethod, InterfaceStress, Thermo, ViscosityReduction,
};
use fsisph_support::*;
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_integrators::{IntegratorConfig, Simulation};
use sph_kernels::WendlandC4;
use sph_neighbors::{CellList, Domain, NeighborSearch};
use std::sync::Arc;

/// A periodic 2-D box: a dense stiff disk (stiffened gas, continuity density) in a light gas,
/// 100:1, with a random velocity field and jittered
/// positions.
fn scene(n: usize, seed: u64) -> (Particles<2>, Materials, Domain<2>) {
    let mut materials = Materials::new();
    materials.add("gas", gas(1.4)).unwrap();
    let mut water = Material::fluid(Arc::new(sph_eos::StiffenedGas::new(4.4, 1.0).unwrap()));
    water.density = DensityUpdate::Continuity;
    materials.add("liquid", water).unwrap();
    let dx = 1.0 / n as f64;
    let mut rnd = uniform_centred(seed);
    let mut p = Particles::<2>::new();
    for b in 0..n {
        for a in 0..n {
            let x = Vector::<2>::new(
                (a as f64 + 0.5 + 0.2 * rnd()) * dx,
                (b as f64 + 0.5 + 0.2 * rnd()) * dx,
            );
            let inside = (x - Vector::<2>::new(0.5, 0.5)).norm() < 0.3;
            let rho = if inside { 100.0 } else { 1.0 };
            // Pressure ≈ 1 on both sides: gas u = P/((γ−1)ρ); liquid P = 3.4ρu − 4.4.
            let u = if inside {
                (1.0 + 4.4) / (3.4 * rho)
            } else {
                1.0 / (0.4 * rho)
            };
            p.push(ParticleInit {
                pos: x,
                vel: Vector::<2>::new(0.3 * rnd(), 0.3 * rnd()),
                mass: rho * dx * dx,
                rho,
                u: u * (1.0 + 0.1 * rnd()),
                h: 4.0 * dx,
                material: MaterialId(inside as u16),
            });
        }
    }
    let domain = Domain::periodic(Vector::<2>::zeros(), Vector::<2>::new(1.0, 1.0));
    (p, materials, domain)
}

fn variants() -> Vec<(&'static str, FsisphConfig)> {
    let mut out = vec![
        ("paper", FsisphConfig::paper()),
        ("hllc", FsisphConfig::hllc()),
    ];
    let mut c = FsisphConfig::paper();
    c.energy_partition = EnergyPartition::DefectSplit;
    out.push(("paper+defect", c));
    let mut c = FsisphConfig::hllc();
    c.energy_partition = EnergyPartition::PaperFij;
    out.push(("hllc+fij", c));
    let mut c = FsisphConfig::paper();
    c.conditions.default = fsisph_hydro::ConditionKind::NoSlip;
    out.push(("paper no-slip", c));
    let mut c = FsisphConfig::hllc();
    c.interface_stress = InterfaceStress::Averaged;
    c.viscosity_reduction = ViscosityReduction::Normals;
    c.interface_state = InterfaceMethod::Modulus {
        volume_gradient_weights: false,
    };
    out.push(("hllc modulus/averaged/normals", c));
    // The paper preset with the linear gradient correction, the hllc preset without it.
    for (name, mut c) in [
        ("paper+linear-correction", FsisphConfig::paper()),
        ("hllc-no-linear-correction", FsisphConfig::hllc()),
    ] {
        c.linear_correction = !c.linear_correction;
        out.push((name, c));
    }
    out
}

/// One evaluation: Σ m_i v̇_i = 0 and Σ m_i (u̇_i + v_i^½·v̇_i) = 0 to round-off, relative to
/// Σ m_i |v̇_i| and Σ m_i |u̇_i| (tolerance 1e-13: a few hundred additions of
/// O(1) terms in double precision).
#[test]
fn one_evaluation_conserves_momentum_and_energy_for_every_option() {
    let (p, materials, domain) = scene(24, 7);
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
    for (name, cfg) in variants() {
        let mut f = Fsisph::new(WendlandC4, viscosity(4.0), cfg).unwrap();
        let mut th = Thermo::default();
        let mut d = fsisph_hydro::Derivatives::zeros(p.len());
        for _ in 0..3 {
            f.update_aux(&sys, &mut th).unwrap();
            let _ = f.dt_vote(&sys, &th, &d, 0.25);
            f.evaluate(&sys, &th, &mut d).unwrap();
        }
        let dt = 1e-3;
        let vh: Vec<Vector<2>> = (0..p.len())
            .map(|i| p.vel()[i] + d.dvdt[i] * (0.5 * dt))
            .collect();
        let mut du = vec![0.0; p.len()];
        f.compatible_dudt(&sys, &th, &vh, &d.dudt, &mut du);
        let m = p.mass();
        let mom: Vector<2> = (0..p.len()).map(|i| d.dvdt[i] * m[i]).sum();
        let scale_m: f64 = (0..p.len()).map(|i| m[i] * d.dvdt[i].norm()).sum();
        let e: f64 = (0..p.len())
            .map(|i| m[i] * (du[i] + vh[i].dot(&d.dvdt[i])))
            .sum();
        let scale_e: f64 = (0..p.len()).map(|i| m[i] * du[i].abs()).sum();
        eprintln!(
            "{name}: momentum {:.2e}, energy {:.2e}, interface pairs {}",
            mom.norm() / scale_m,
            e / scale_e,
            f.interface_pair_count()
        );
        assert!(f.interface_pair_count() > 0);
        assert!(mom.norm() < 1e-13 * scale_m, "{name}: momentum {mom:?}");
        assert!(e.abs() < 1e-13 * scale_e, "{name}: energy {e}");
    }
}

/// 1000 RK2 steps of the periodic two-material scene (no boundaries): total energy to
/// |ΔE/E| < 1e-12 (validation.md §10.1 asks 1e-10; a compatible scheme loses only the
/// round-off of the per-particle sums, ~1e-16 per step) and momentum to round-off, for both
/// energy partitions, both presets (hllc with its linear gradient correction, paper without),
/// and the paper preset with the correction.
#[test]
fn thousand_steps_conserve_energy_with_both_partitions() {
    let mut linear = FsisphConfig::paper();
    linear.linear_correction = true;
    for partition in [EnergyPartition::PaperFij, EnergyPartition::DefectSplit] {
        for base in [FsisphConfig::paper(), FsisphConfig::hllc(), linear.clone()] {
            let (p, materials, domain) = scene(12, 11);
            let mut cfg = base;
            cfg.energy_partition = partition;
            let cfg_linear = cfg.linear_correction;
            let f = AnyForm::<2>::with_config(cfg, viscosity(4.0));
            let mut sim = Simulation::new(
                p,
                materials,
                domain,
                f,
                CellList::default(),
                IntegratorConfig::default(),
            )
            .unwrap();
            sim.initialize().unwrap();
            let e0 = sim.total_energy();
            let p0 = sim.total_momentum();
            let pscale: f64 = {
                let q = sim.real_particles();
                (0..q.len()).map(|i| q.mass()[i] * q.vel()[i].norm()).sum()
            };
            let mut worst_step = 0.0f64;
            let mut e_prev = e0;
            for _ in 0..1000 {
                sim.step(f64::INFINITY).unwrap();
                let e = sim.total_energy();
                worst_step = worst_step.max(((e - e_prev) / e0).abs());
                e_prev = e;
            }
            let de = ((sim.total_energy() - e0) / e0).abs();
            let dp = (sim.total_momentum() - p0).norm() / pscale;
            eprintln!(
                "{} {partition:?} (linear correction {}): t = {:.3e}, |dE/E| = {de:.2e} (worst step {worst_step:.1e}), |dP|/Σm|v| = {dp:.2e}",
                sim.formulation().name(),
                cfg_linear,
                sim.time()
            );
            assert!(de < 1e-12, "{partition:?}: dE/E = {de}");
            assert!(dp < 1e-12, "{partition:?}: dP = {dp}");
        }
    }
}

//! Sod shock tube (validation.md §1.2–1.4) with classic SPH against the exact Riemann solution.

use fsisph_hydro::{
    ClassicSph, Derivatives, DtVote, Formulation, HydroError, HydroSystem, LimitedMonaghanGingold,
    Material, Materials, MonaghanGingold, Psph, PsphConfig, SphConfig, Thermo,
};
use sph_analysis::norms::mean_norms;
use sph_analysis::riemann::{GasState, solve};
use sph_core::{MaterialId, ParticleInit, Particles, Vector};
use sph_eos::GammaLawGas;
use sph_integrators::{IntegratorConfig, IntegratorKind, ReflectingWall, Simulation, WallSide};
use sph_kernels::WendlandC4;
use sph_neighbors::{CellList, Domain};
use std::sync::Arc;

struct SodResult {
    l1_rho: f64,
    l1_p: f64,
    l1_v: f64,
    energy_drift: f64,
}

type SodSim = Simulation<1, ClassicSph<1, WendlandC4, LimitedMonaghanGingold>, CellList>;

fn sod_sim(n_left: usize, kind: IntegratorKind) -> SodSim {
    let icfg = IntegratorConfig {
        kind,
        ..Default::default()
    };
    sod_sim_with(n_left, icfg, false, sph)
}

/// Classic SPH with the viscosity `q` and `n_per_h`.
fn sph(
    q: LimitedMonaghanGingold,
    n_per_h: f64,
) -> ClassicSph<1, WendlandC4, LimitedMonaghanGingold> {
    let mut cfg = SphConfig::default();
    cfg.smoothing.n_per_h = n_per_h;
    ClassicSph::new(WendlandC4, q, cfg)
}

/// PSPH with the viscosity `q` and `n_per_h`.
fn psph(q: LimitedMonaghanGingold, n_per_h: f64) -> Psph<1, WendlandC4, LimitedMonaghanGingold> {
    let mut cfg = PsphConfig::default();
    cfg.smoothing.n_per_h = n_per_h;
    Psph::new(WendlandC4, q, cfg)
}

/// The Sod set-up with integrator settings `icfg`, the Balsara switch on or off, and the
/// formulation `make(viscosity, n_per_h)`.
fn sod_sim_with<F: Formulation<1>>(
    n_left: usize,
    icfg: IntegratorConfig,
    balsara: bool,
    make: impl FnOnce(LimitedMonaghanGingold, f64) -> F,
) -> Simulation<1, F, CellList> {
    let gamma = 1.4;
    let mut materials = Materials::new();
    materials
        .add(
            "gas",
            Material::fluid(Arc::new(GammaLawGas::new(gamma).unwrap())),
        )
        .unwrap();
    let n_per_h = 4.0;
    let dx_l = 0.5 / n_left as f64;
    let n_right = n_left / 8;
    let dx_r = 0.5 / n_right as f64;
    let m = dx_l; // ρ_L dx_L
    let mut p = Particles::<1>::new();
    for k in 0..n_left {
        p.push(ParticleInit {
            pos: Vector::<1>::new((k as f64 + 0.5) * dx_l),
            vel: Vector::<1>::zeros(),
            mass: m,
            rho: 1.0,
            u: 1.0 / ((gamma - 1.0) * 1.0),
            h: n_per_h * dx_l,
            material: MaterialId(0),
        });
    }
    for k in 0..n_right {
        p.push(ParticleInit {
            pos: Vector::<1>::new(0.5 + (k as f64 + 0.5) * dx_r),
            vel: Vector::<1>::zeros(),
            mass: m,
            rho: 0.125,
            u: 0.1 / ((gamma - 1.0) * 0.125),
            h: n_per_h * dx_r,
            material: MaterialId(0),
        });
    }
    let q = LimitedMonaghanGingold::new(
        MonaghanGingold {
            c_l: 1.0,
            c_q: 2.0,
            balsara,
            epsilon2: 1e-2,
        },
        n_per_h,
    );
    let f = make(q, n_per_h);
    let mut sim =
        Simulation::new(p, materials, Domain::open(), f, CellList::default(), icfg).unwrap();
    sim.add_wall(ReflectingWall {
        axis: 0,
        position: 0.0,
        side: WallSide::Lower,
    });
    sim.add_wall(ReflectingWall {
        axis: 0,
        position: 1.0,
        side: WallSide::Upper,
    });
    sim.initialize().unwrap();
    sim
}

fn run_sod(n_left: usize, kind: IntegratorKind) -> SodResult {
    let gamma = 1.4;
    let mut sim = sod_sim(n_left, kind);
    let e0 = sim.total_energy();
    let t_end = 0.2;
    while sim.time() < t_end {
        sim.step(t_end).unwrap();
    }
    let exact = solve(
        &GasState::ideal(1.0, 0.0, 1.0, gamma).unwrap(),
        &GasState::ideal(0.125, 0.0, 0.1, gamma).unwrap(),
    )
    .unwrap();
    let parts = sim.real_particles();
    let thermo = sim.output_thermo().unwrap();
    let x: Vec<f64> = parts.pos().iter().map(|v| v.x).collect();
    let ex: Vec<_> = x
        .iter()
        .map(|&xi| exact.sample((xi - 0.5) / t_end))
        .collect();
    let rho_e: Vec<f64> = ex.iter().map(|s| s.rho).collect();
    let p_e: Vec<f64> = ex.iter().map(|s| s.p).collect();
    let v_e: Vec<f64> = ex.iter().map(|s| s.u).collect();
    let v: Vec<f64> = parts.vel().iter().map(|v| v.x).collect();
    let l1 = |c: &[f64], e: &[f64]| mean_norms(&x, c, e, 0.1, 0.9).unwrap().l1;
    SodResult {
        l1_rho: l1(parts.rho(), &rho_e),
        l1_p: l1(&thermo.pressure, &p_e),
        l1_v: l1(&v, &v_e),
        energy_drift: ((sim.total_energy() - e0) / e0).abs(),
    }
}

#[test]
fn sod_classic_sph_rk2_meets_the_l1_gates() {
    let r = run_sod(400, IntegratorKind::Rk2);
    eprintln!(
        "RK2 N_L=400: L1 rho {:.5} P {:.5} v {:.5} dE/E {:.2e}",
        r.l1_rho, r.l1_p, r.l1_v, r.energy_drift
    );
    // Gates of validation.md §1.4 (≈1.5× an independent classic SPH at this resolution).
    assert!(r.l1_rho < 0.0075, "L1(rho) = {}", r.l1_rho);
    assert!(r.l1_p < 0.008, "L1(P) = {}", r.l1_p);
    assert!(r.l1_v < 0.016, "L1(v) = {}", r.l1_v);
}

#[test]
fn sod_leapfrog() {
    let r = run_sod(400, IntegratorKind::LeapfrogKdk);
    eprintln!(
        "KDK N_L=400: L1 rho {:.5} P {:.5} v {:.5} dE/E {:.2e}",
        r.l1_rho, r.l1_p, r.l1_v, r.energy_drift
    );
    assert!(r.l1_rho < 0.0075, "L1(rho) = {}", r.l1_rho);
}

/// Leapfrog KDK drifts with the half-step velocity: without XSPH, x_{n+1} = x_n + Δt v_{n+½}
/// with v_{n+½} = v_n + a_n Δt/2, bit for bit (away from the walls). The drift adds the XSPH
/// offset dx/dt − v relative to the velocity of the evaluation that produced dx/dt; until
/// 2026-12-20 it subtracted v_n instead, which added (a_{n−1} − a_n) Δt/2 to every drift.
#[test]
fn leapfrog_drifts_with_the_half_step_velocity() {
    let mut sim = sod_sim(200, IntegratorKind::LeapfrogKdk);
    for _ in 0..20 {
        sim.step(0.2).unwrap();
    }
    let n = sim.n_real();
    let x0: Vec<Vector<1>> = sim.particles().pos()[..n].to_vec();
    let v0: Vec<Vector<1>> = sim.particles().vel()[..n].to_vec();
    let a0: Vec<Vector<1>> = sim.derivatives().dvdt.clone();
    let dt = sim.step(0.2).unwrap().dt;
    let mut moved = 0;
    for i in 0..n {
        // Far from both walls (the mirror ghosts do not touch the drift, but stay clear).
        if !(0.1..0.9).contains(&x0[i].x) {
            continue;
        }
        let v_half = v0[i] + a0[i] * (0.5 * dt);
        assert_eq!(
            sim.particles().pos()[i],
            x0[i] + v_half * dt,
            "particle {i}"
        );
        moved += usize::from(a0[i].x != 0.0);
    }
    assert!(moved > 10, "only {moved} accelerated particles checked");
}

/// A formulation that undoes a failed step the trait's default way, by restoring a copy of
/// its whole state (`begin_step` and `undo_step` not overridden): the reference for the
/// buffer swap with which classic SPH undoes its evaluation.
struct UndoByCopy<F>(F);

impl<F: Formulation<1>> Formulation<1> for UndoByCopy<F> {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn kernel_extent(&self) -> f64 {
        self.0.kernel_extent()
    }
    fn pre_step(&mut self, sys: &HydroSystem<'_, 1>, rho: &mut [f64]) -> Result<(), HydroError> {
        self.0.pre_step(sys, rho)
    }
    fn update_aux(
        &mut self,
        sys: &HydroSystem<'_, 1>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        self.0.update_aux(sys, thermo)
    }
    fn update_thermo(
        &mut self,
        sys: &HydroSystem<'_, 1>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        self.0.update_thermo(sys, thermo)
    }
    fn evaluate(
        &mut self,
        sys: &HydroSystem<'_, 1>,
        thermo: &Thermo,
        out: &mut Derivatives<1>,
    ) -> Result<(), HydroError> {
        self.0.evaluate(sys, thermo, out)
    }
    fn compatible_dudt(
        &self,
        sys: &HydroSystem<'_, 1>,
        thermo: &Thermo,
        v_half: &[Vector<1>],
        dudt0: &[f64],
        out: &mut [f64],
    ) {
        self.0.compatible_dudt(sys, thermo, v_half, dudt0, out)
    }
    fn save_state_into(&self, out: &mut Vec<f64>) {
        self.0.save_state_into(out)
    }
    fn memory_bytes(&self) -> usize {
        self.0.memory_bytes()
    }
    fn restore_state(&mut self, data: &[f64]) -> Result<(), HydroError> {
        self.0.restore_state(data)
    }
    fn particles_changed(&mut self, keep: &[bool], added: usize) {
        self.0.particles_changed(keep, added)
    }
    fn dt_vote(
        &self,
        sys: &HydroSystem<'_, 1>,
        thermo: &Thermo,
        derivs: &Derivatives<1>,
        cfl: f64,
    ) -> DtVote {
        self.0.dt_vote(sys, thermo, derivs, cfl)
    }
    fn velocity_gradient(&self) -> &[sph_core::Tensor<1>] {
        self.0.velocity_gradient()
    }
}

/// Classic SPH undoes a rejected step by swapping back the buffers its evaluation retired
/// instead of restoring a copy of its state (`Formulation::undo_step`; 72 B per particle
/// less in 2-D). With the mid-step Δt check at its strictest (fraction 1, so that many steps
/// are rejected and retried from their start) RK2 and leapfrog Sod runs, walls and their
/// ghosts included, end bitwise where the same runs end when every rejected step is undone
/// from a copy; and they do retry (the comparison would be empty otherwise).
#[test]
fn rejected_steps_undo_classic_sph_exactly_as_a_copy_would() {
    rejected_steps_undo_as_a_copy_would(sph, |q, n| UndoByCopy(sph(q, n)));
}

/// The same for PSPH, which shares classic SPH's lagged fields and their undo
/// (`fsisph_hydro::lagged`).
#[test]
fn rejected_steps_undo_psph_exactly_as_a_copy_would() {
    rejected_steps_undo_as_a_copy_would(psph, |q, n| UndoByCopy(psph(q, n)));
}

fn rejected_steps_undo_as_a_copy_would<F: Formulation<1>, G: Formulation<1>>(
    make: impl Fn(LimitedMonaghanGingold, f64) -> F,
    by_copy: impl Fn(LimitedMonaghanGingold, f64) -> G,
) {
    for kind in [IntegratorKind::Rk2, IntegratorKind::LeapfrogKdk] {
        let icfg = IntegratorConfig {
            kind,
            dt_check_fraction: 1.0,
            step_retries: 10,
            ..Default::default()
        };
        // The Balsara switch on, so that its factors are part of what is undone.
        let mut swap = sod_sim_with(100, icfg, true, &make);
        let mut copy = sod_sim_with(100, icfg, true, &by_copy);
        let t_end = 0.05;
        while swap.time() < t_end {
            swap.step(t_end).unwrap();
        }
        while copy.time() < t_end {
            copy.step(t_end).unwrap();
        }
        assert!(
            swap.retried_steps() >= 5,
            "{kind:?}: {}",
            swap.retried_steps()
        );
        assert_eq!(swap.retried_steps(), copy.retried_steps(), "{kind:?}");
        assert!(
            swap.state_bits() == copy.state_bits(),
            "{kind:?}: the two undos diverged"
        );
    }
}

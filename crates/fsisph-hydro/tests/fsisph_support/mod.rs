//! Shared set-ups of the PSPH / FSISPH validation tests (not a test file itself).
#![allow(dead_code)]

use fsisph_hydro::{
    AnyViscosity, ClassicSph, Formulation, Fsisph, FsisphConfig, LimitedMonaghanGingold,
    MonaghanGingold, Psph, PsphConfig, SphConfig,
};
use sph_analysis::norms::{mean_norms, spheral_gridpnorm};
use sph_analysis::riemann::{GasState, solve};
use sph_core::{Dim, Dimension, MaterialId, ParticleInit, Particles, Vector};
use sph_eos::GammaLawGas;
use sph_integrators::{IntegratorConfig, ReflectingWall, Simulation, WallSide};
use sph_kernels::KernelKind;
use sph_neighbors::{CellList, Domain};
use std::sync::Arc;

pub use fsisph_hydro::{Material, Materials};

/// The three formulations the validation compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    Sph,
    Psph,
    FsisphPaper,
    FsisphHllc,
}

impl Form {
    pub fn label(self) -> &'static str {
        match self {
            Form::Sph => "sph",
            Form::Psph => "psph",
            Form::FsisphPaper => "fsisph-paper",
            Form::FsisphHllc => "fsisph-hllc",
        }
    }
}

/// The limited Monaghan–Gingold viscosity of tests/sod.rs (C_l = 1, C_q = 2, no Balsara).
pub fn viscosity(n_per_h: f64) -> AnyViscosity {
    AnyViscosity::Limited(LimitedMonaghanGingold::new(
        MonaghanGingold {
            c_l: 1.0,
            c_q: 2.0,
            balsara: false,
            epsilon2: 1e-2,
        },
        n_per_h,
    ))
}

/// One of the formulations, run-time selected (a test-side enum so every scene is written once;
/// its size does not matter: one per simulation).
#[allow(clippy::large_enum_variant)]
pub enum AnyForm<const D: usize> {
    Sph(ClassicSph<D, KernelKind, AnyViscosity>),
    Psph(Psph<D, KernelKind, AnyViscosity>),
    Fsisph(Fsisph<D, KernelKind, AnyViscosity>),
}

impl<const D: usize> AnyForm<D>
where
    Dim<D>: Dimension<D>,
    KernelKind: sph_kernels::Kernel<D>,
{
    pub fn new(form: Form, n_per_h: f64, q: AnyViscosity) -> Self {
        Self::with_kernel(form, KernelKind::WendlandC4, n_per_h, q)
    }

    pub fn with_kernel(form: Form, kernel: KernelKind, n_per_h: f64, q: AnyViscosity) -> Self {
        match form {
            Form::Sph => {
                let mut c = SphConfig::default();
                c.smoothing.n_per_h = n_per_h;
                AnyForm::Sph(ClassicSph::new(kernel, q, c))
            }
            Form::Psph => {
                let mut c = PsphConfig::default();
                c.smoothing.n_per_h = n_per_h;
                AnyForm::Psph(Psph::new(kernel, q, c))
            }
            Form::FsisphPaper | Form::FsisphHllc => {
                let mut c = if form == Form::FsisphPaper {
                    FsisphConfig::paper()
                } else {
                    FsisphConfig::hllc()
                };
                c.smoothing.n_per_h = n_per_h;
                AnyForm::Fsisph(Fsisph::new(kernel, q, c).unwrap())
            }
        }
    }

    pub fn with_config(config: FsisphConfig, q: AnyViscosity) -> Self {
        AnyForm::Fsisph(Fsisph::new(KernelKind::WendlandC4, q, config).unwrap())
    }
}

macro_rules! delegate {
    ($self:ident, $f:ident => $e:expr) => {
        match $self {
            AnyForm::Sph($f) => $e,
            AnyForm::Psph($f) => $e,
            AnyForm::Fsisph($f) => $e,
        }
    };
}

impl<const D: usize> Formulation<D> for AnyForm<D>
where
    Dim<D>: Dimension<D>,
    KernelKind: sph_kernels::Kernel<D>,
{
    fn name(&self) -> &'static str {
        delegate!(self, f => f.name())
    }
    fn kernel_extent(&self) -> f64 {
        delegate!(self, f => f.kernel_extent())
    }
    fn pre_step(
        &mut self,
        sys: &fsisph_hydro::HydroSystem<'_, D>,
        rho: &mut [f64],
    ) -> Result<(), fsisph_hydro::HydroError> {
        delegate!(self, f => f.pre_step(sys, rho))
    }
    fn update_aux(
        &mut self,
        sys: &fsisph_hydro::HydroSystem<'_, D>,
        thermo: &mut fsisph_hydro::Thermo,
    ) -> Result<(), fsisph_hydro::HydroError> {
        delegate!(self, f => f.update_aux(sys, thermo))
    }
    fn evaluate(
        &mut self,
        sys: &fsisph_hydro::HydroSystem<'_, D>,
        thermo: &fsisph_hydro::Thermo,
        out: &mut fsisph_hydro::Derivatives<D>,
    ) -> Result<(), fsisph_hydro::HydroError> {
        delegate!(self, f => f.evaluate(sys, thermo, out))
    }
    fn compatible_dudt(
        &self,
        sys: &fsisph_hydro::HydroSystem<'_, D>,
        thermo: &fsisph_hydro::Thermo,
        v_half: &[Vector<D>],
        dudt0: &[f64],
        out: &mut [f64],
    ) {
        delegate!(self, f => f.compatible_dudt(sys, thermo, v_half, dudt0, out))
    }
    fn save_state_into(&self, out: &mut Vec<f64>) {
        delegate!(self, f => f.save_state_into(out))
    }
    fn memory_bytes(&self) -> usize {
        delegate!(self, f => Formulation::memory_bytes(f))
    }
    fn restore_state(&mut self, data: &[f64]) -> Result<(), fsisph_hydro::HydroError> {
        delegate!(self, f => f.restore_state(data))
    }
    fn dt_vote(
        &self,
        sys: &fsisph_hydro::HydroSystem<'_, D>,
        thermo: &fsisph_hydro::Thermo,
        derivs: &fsisph_hydro::Derivatives<D>,
        cfl: f64,
    ) -> fsisph_hydro::DtVote {
        delegate!(self, f => f.dt_vote(sys, thermo, derivs, cfl))
    }
}

pub type Sim<const D: usize> = Simulation<D, AnyForm<D>, CellList>;

pub fn gas(gamma: f64) -> Material {
    Material::fluid(Arc::new(GammaLawGas::new(gamma).unwrap()))
}

/// 1-D walls at both ends.
pub fn walls_1d(sim: &mut Sim<1>, lo: f64, hi: f64) {
    sim.add_wall(ReflectingWall {
        axis: 0,
        position: lo,
        side: WallSide::Lower,
    });
    sim.add_wall(ReflectingWall {
        axis: 0,
        position: hi,
        side: WallSide::Upper,
    });
}

pub struct SodResult {
    pub l1_rho: f64,
    pub l1_p: f64,
    pub l1_v: f64,
    pub energy_drift: f64,
}

/// The Sod set-up of sph-integrators/tests/sod.rs (γ = 1.4, equal masses, N_L particles in
/// [0, 0.5], walls, Wendland C4, n_perh 4, limited MG C_l = 1, C_q = 2), L1 over [0.1, 0.9].
pub fn run_sod(form: Form, n_left: usize) -> SodResult {
    let gamma = 1.4;
    let mut materials = Materials::new();
    materials.add("gas", gas(gamma)).unwrap();
    let n_per_h = 4.0;
    let dx_l = 0.5 / n_left as f64;
    let n_right = n_left / 8;
    let dx_r = 0.5 / n_right as f64;
    let m = dx_l;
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
    let f = AnyForm::new(form, n_per_h, viscosity(n_per_h));
    let mut sim = Simulation::new(
        p,
        materials,
        Domain::open(),
        f,
        CellList::default(),
        IntegratorConfig::default(),
    )
    .unwrap();
    walls_1d(&mut sim, 0.0, 1.0);
    sim.initialize().unwrap();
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

/// Planar Noh (validation.md §3.2): x ∈ [0, 1], wall at 0, N particles, ρ = 1, v = −1,
/// u ≈ 0 (P0 = 1e-6... here u = 1e-6/((γ−1)ρ)), γ = 5/3, t = 0.6; returns the integral L1(ρ) over
/// [0.05, 0.35] against the analytic solution.
/// Planar Noh (validation.md §3.2) with the given kernel, n_perh and limited-viscosity
/// coefficients; returns L1(ρ) in the reference code's windowed-mean norm over [0.05, 0.35].
pub fn run_noh(form: Form, n: usize, kernel: KernelKind, n_per_h: f64, c_l: f64, c_q: f64) -> f64 {
    let f = AnyForm::with_kernel(form, kernel, n_per_h, noh_viscosity(n_per_h, c_l, c_q));
    run_noh_with(f, n, n_per_h)
}

/// The limited Monaghan–Gingold viscosity of the planar Noh runs.
pub fn noh_viscosity(n_per_h: f64, c_l: f64, c_q: f64) -> AnyViscosity {
    AnyViscosity::Limited(LimitedMonaghanGingold::new(
        MonaghanGingold {
            c_l,
            c_q,
            balsara: false,
            epsilon2: 1e-2,
        },
        n_per_h,
    ))
}

/// Planar Noh (N particles, n_per_h for the initial h) with a ready formulation: L1(ρ) at
/// t = 0.6 in the reference code's windowed norm.
pub fn run_noh_with(f: AnyForm<1>, n: usize, n_per_h: f64) -> f64 {
    run_noh_cfl(f, n, n_per_h, IntegratorConfig::default().cfl).0
}

/// As [`run_noh_with`] with the CFL factor `cfl`: (L1(ρ), steps taken, whether the viscous
/// diffusion limit set any step).
pub fn run_noh_cfl(f: AnyForm<1>, n: usize, n_per_h: f64, cfl: f64) -> (f64, u64, bool) {
    let gamma = 5.0 / 3.0;
    let mut materials = Materials::new();
    materials.add("gas", gas(gamma)).unwrap();
    let dx = 1.0 / n as f64;
    let mut p = Particles::<1>::new();
    for k in 0..n {
        p.push(ParticleInit {
            pos: Vector::<1>::new((k as f64 + 0.5) * dx),
            vel: Vector::<1>::new(-1.0),
            mass: dx,
            rho: 1.0,
            u: 1e-6 / ((gamma - 1.0) * 1.0),
            h: n_per_h * dx,
            material: MaterialId(0),
        });
    }
    let mut sim = Simulation::new(
        p,
        materials,
        Domain::open(),
        f,
        CellList::default(),
        IntegratorConfig {
            cfl,
            ..IntegratorConfig::default()
        },
    )
    .unwrap();
    sim.add_wall(ReflectingWall {
        axis: 0,
        position: 0.0,
        side: WallSide::Lower,
    });
    sim.initialize().unwrap();
    let t_end = 0.6;
    let mut viscous_limited = false;
    while sim.time() < t_end {
        let report = sim.step(t_end).unwrap();
        viscous_limited |= report.vote.reason == "viscous diffusion";
    }
    let parts = sim.real_particles();
    let x: Vec<f64> = parts.pos().iter().map(|v| v.x).collect();
    // Analytic planar Noh: ρ = 4 behind the shock at x_s = t/3, 1 ahead (validation.md §3.1).
    let xs = t_end / 3.0;
    let exact: Vec<f64> = x
        .iter()
        .map(|&xi| if xi < xs { 4.0 } else { 1.0 })
        .collect();
    let l1 = spheral_gridpnorm(&x, parts.rho(), &exact, 0.05, 0.35)
        .unwrap()
        .l1;
    (l1, sim.steps(), viscous_limited)
}

/// The pressure the formulation itself works with, for the real particles: PSPH's smoothed
/// P̄, the EOS pressure of the current state otherwise.
pub fn formulation_pressure<const D: usize>(sim: &Sim<D>) -> Vec<f64>
where
    Dim<D>: Dimension<D>,
    KernelKind: sph_kernels::Kernel<D>,
{
    let n = sim.n_real();
    match sim.formulation() {
        AnyForm::Psph(f) if f.smoothed_pressure().len() >= n => f.smoothed_pressure()[..n].to_vec(),
        _ => sim.output_thermo().unwrap().pressure,
    }
}

/// A seeded generator of uniform numbers in [−0.5, 0.5) (64-bit LCG, top 53 bits): test
/// inputs that are random-looking but the same on every machine.
pub fn uniform_centred(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }
}

/// A jittered n² lattice on the periodic unit box (each particle moved by up to ±5 % of a
/// spacing, in a fixed pattern), h = `h_per_dx` spacings; `at(x)` gives a particle's
/// (velocity, density, specific energy, material), its mass is ρ dx².
pub fn jittered_box(
    n: usize,
    h_per_dx: f64,
    at: impl Fn(Vector<2>) -> (Vector<2>, f64, f64, u16),
) -> Particles<2> {
    let dx = 1.0 / n as f64;
    let mut p = Particles::<2>::new();
    for b in 0..n {
        for a in 0..n {
            let jit = 0.1 * dx * (((a * 7 + b * 13) % 11) as f64 / 11.0 - 0.5);
            let x = Vector::<2>::new((a as f64 + 0.5) * dx + jit, (b as f64 + 0.5) * dx - jit);
            let (vel, rho, u, material) = at(x);
            p.push(ParticleInit {
                pos: x,
                vel,
                mass: rho * dx * dx,
                rho,
                u,
                h: h_per_dx * dx,
                material: MaterialId(material),
            });
        }
    }
    p
}

/// A rayon pool of `threads` threads, for the thread-count determinism checks.
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

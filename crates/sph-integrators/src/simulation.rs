//! The time-step driver: predictor–corrector midpoint RK2 (the reference code's
//! CheapSynchronousRK2, spec §4.1) and leapfrog kick–drift–kick, both with the compatible
//! energy update (Owen 2014) so that total energy is conserved to round-off.

use crate::packages::{BodyForce, Inflow, Outflow, ReflectingWall};
use fsisph_hydro::{
    Derivatives, DtVote, Formulation, GhostMap, HydroError, HydroSystem, Materials, Thermo,
    UndoScope, evaluate_eos,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::{Dim, Dimension, Particles, SymTensor, Vector};
use sph_neighbors::{Domain, NeighborError, NeighborSearch, VerletList};
use sph_strength::{StrengthState, advance_stress};
use std::time::Instant;
use thiserror::Error;

/// Which integrator advances the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// Predictor–corrector midpoint RK2 with one derivative evaluation per step (spec §4.1).
    #[default]
    Rk2,
    /// Leapfrog kick–drift–kick, one evaluation per step.
    LeapfrogKdk,
}

/// Integrator settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorConfig {
    /// Integrator.
    pub kind: IntegratorKind,
    /// CFL factor multiplying every time-step criterion (spec §4.3; reference 0.25 for SPH).
    pub cfl: f64,
    /// Largest allowed growth of Δt from one step to the next (reference default 2).
    pub dt_growth: f64,
    /// Smallest allowed Δt; a step that needs less is an error.
    pub dt_min: f64,
    /// Largest allowed Δt.
    pub dt_max: f64,
    /// Δt of the first step's growth limit (the first step is min(vote, dt_initial)).
    pub dt_initial: f64,
    /// Compatible energy update (on by default).
    pub compatible_energy: bool,
    /// Verlet skin as a fraction of the largest support radius (0 rebuilds every time).
    pub skin_fraction: f64,
    /// A step fails when some particle's specific energy falls below
    /// `−negative_energy_tolerance × e_max`, e_max the largest specific energy u + |v|²/2
    /// of the state (0: any u < 0 fails). Cold gas (u ≈ 0, as in Noh or Sedov's ambient)
    /// undershoots under compatible energy (measured in PSPH Noh against e_max = 0.5:
    /// −8e-9 at N = 100, −1.7e-6 at N = 400; PSPH at Mach 1000, −5e-7); 1e-3 lets those runs
    /// finish and stops a collapse (FSISPH on `scenes/extremes/scales.toml` without step
    /// retries: −3e10 J/kg against e_max ~1e6).
    pub negative_energy_tolerance: f64,
    /// How often a step rejected for its state (a negative, non-finite or non-positive
    /// field: [`HydroError::NegativeEnergy`], [`HydroError::NonFinite`],
    /// [`HydroError::NonPositive`]), or by the mid-step Δt check ([`Self::dt_check_fraction`]),
    /// is retried from the same start with Δt halved again (the reference code retries
    /// failed steps up to 10 times, halving Δt each time; spec §4.1). A run whose steps are
    /// never rejected takes exactly the steps it took without retries. 0 (the default) stops
    /// at the first rejected step: on the paper-resolution SPH blob, 10 retries did not get
    /// past the stop but shrank Δt from 4.2e-3 to 1.9e-18 within 90 steps, a stall instead
    /// of a diagnostic (docs/hydro.md), so retries are opt-in.
    pub step_retries: u32,
    /// Mid-step time-step check (the reference code's `allowDtCheck` with `dtCheckFrac`,
    /// spec §4.1 step 5): when the time-step vote of the step's own evaluation (RK2's
    /// mid-point, leapfrog's end point) is below this fraction of the Δt taken, the step is
    /// rejected and retried with Δt halved (within `step_retries`; with no retries the run
    /// stops there with its diagnostic). 0 (the default) turns the
    /// check off; the reference scripts that enable it use 0.5.
    pub dt_check_fraction: f64,
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        Self {
            kind: IntegratorKind::Rk2,
            cfl: 0.25,
            dt_growth: 2.0,
            dt_min: 0.0,
            dt_max: f64::INFINITY,
            dt_initial: f64::INFINITY,
            compatible_energy: true,
            skin_fraction: 0.1,
            negative_energy_tolerance: 1e-3,
            step_retries: 0,
            dt_check_fraction: 0.0,
        }
    }
}

/// True when body forces (gravity) are compiled in: cargo feature `body-forces` (default).
pub const BODY_FORCES: bool = cfg!(feature = "body-forces");

/// True when the stress update of solids is compiled in: cargo feature `strength` (default),
/// which also turns on fsisph-hydro's strength code.
pub const STRENGTH: bool = cfg!(feature = "strength");

/// Errors of the driver.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IntegratorError {
    /// The hydro stopped (non-finite state, unsupported material, ...).
    #[error("step {step}, t = {time}: {source}")]
    Hydro {
        /// Step number.
        step: u64,
        /// Simulation time.
        time: f64,
        /// The cause.
        source: HydroError,
    },
    /// The neighbour search rejected the state (NaN position, particle outside a periodic box).
    #[error("step {step}, t = {time}: neighbour search: {source}")]
    Neighbors {
        /// Step number.
        step: u64,
        /// Simulation time.
        time: f64,
        /// The cause.
        source: NeighborError,
    },
    /// The time step fell below `dt_min` or is not positive.
    #[error(
        "step {step}, t = {time}: time step {dt} below the minimum {dt_min} ({reason} at particle {particle})"
    )]
    TimeStepCollapse {
        /// Step number.
        step: u64,
        /// Simulation time.
        time: f64,
        /// Proposed step.
        dt: f64,
        /// Minimum.
        dt_min: f64,
        /// Criterion.
        reason: &'static str,
        /// Particle.
        particle: usize,
    },
    /// The step's own evaluation asks for a much shorter step than the one being taken
    /// ([`IntegratorConfig::dt_check_fraction`]); the step is retried with Δt halved.
    #[error(
        "step {step}, t = {time}: the step's own evaluation votes Δt = {vote} ({reason} at particle {particle}), below {fraction} × the step {dt} being taken"
    )]
    DtCheck {
        /// Step number (the last good state).
        step: u64,
        /// Simulation time (the last good state).
        time: f64,
        /// The step being taken.
        dt: f64,
        /// The vote of its evaluation.
        vote: f64,
        /// `dt_check_fraction`.
        fraction: f64,
        /// Criterion of the vote.
        reason: &'static str,
        /// Particle of the vote.
        particle: usize,
    },
    /// The scene asks for physics this build was compiled without.
    #[error(
        "{what} are not compiled into this build (cargo feature `{feature}` of sph-integrators is off)"
    )]
    NotCompiled {
        /// What was asked for.
        what: &'static str,
        /// The cargo feature that compiles it in.
        feature: &'static str,
    },
    /// A configuration value is out of range.
    #[error("`{key}` = {value} is outside the allowed range {allowed}")]
    Config {
        /// Key.
        key: &'static str,
        /// Value.
        value: f64,
        /// Allowed range.
        allowed: &'static str,
    },
    /// A checkpoint does not fit this simulation.
    #[error("checkpoint does not match the simulation: {0}")]
    Checkpoint(String),
}

/// Wall time spent in each phase of the steps so far (seconds), the app's profile output.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTimes {
    /// Neighbour search (skin checks and rebuilds) and ghost construction.
    pub neighbors: f64,
    /// Start-of-step summations (density).
    pub summation: f64,
    /// Derived fields: EOS and correction factors.
    pub aux: f64,
    /// Derivative evaluation (the force loop).
    pub evaluate: f64,
    /// Compatible-energy passes.
    pub compatible: f64,
    /// State updates, boundaries and the time-step vote.
    pub update: f64,
}

impl PhaseTimes {
    /// Sum of all phases.
    pub fn total(&self) -> f64 {
        self.neighbors + self.summation + self.aux + self.evaluate + self.compatible + self.update
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Step taken.
    pub dt: f64,
    /// The criterion that limited it.
    pub vote: DtVote,
    /// Whether the neighbour table was rebuilt during the step.
    pub rebuilt_neighbors: usize,
    /// Attempts of this step rejected for their state before it succeeded (each retry
    /// halves Δt; [`IntegratorConfig::step_retries`]).
    pub retries: u32,
}

/// A step error that a shorter step may avoid: the new state has a negative energy, a
/// non-finite or a non-positive field. Configuration, input and time-step errors are not.
fn rejected_state(e: &IntegratorError) -> bool {
    matches!(
        e,
        IntegratorError::Hydro {
            source: HydroError::NegativeEnergy { .. }
                | HydroError::NonFinite { .. }
                | HydroError::NonPositive { .. },
            ..
        } | IntegratorError::DtCheck { .. }
    )
}

/// The integrator's own state, everything a bitwise restart needs besides the particles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IntegratorState<const D: usize> {
    /// Simulation time.
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Last step size.
    pub dt_last: f64,
    /// Derivatives of the last evaluation.
    pub derivs: Derivatives<D>,
    /// du/dt applied in the last update (compatible form).
    pub dudt_used: Vec<f64>,
    /// Velocities of the last evaluation's state (leapfrog).
    pub v_eval: Vec<Vector<D>>,
    /// Leapfrog: u of the last evaluation's state (for its pressures).
    pub u_eval: Vec<f64>,
    /// The formulation's private state (lagged fields).
    pub formulation: Vec<f64>,
    /// True once the initial evaluation has been done.
    pub initialized: bool,
}

/// The system view built from the simulation's fields (a macro so that the formulation can be
/// borrowed mutably beside it).
macro_rules! system {
    ($s:expr) => {
        HydroSystem {
            particles: &$s.particles,
            n_real: $s.n_real,
            ghosts: &$s.ghosts,
            neighbors: $s.search.list(),
            domain: &$s.domain,
            materials: &$s.materials,
        }
    };
}

/// A running simulation: particles, materials, formulation, neighbour search and packages.
pub struct Simulation<const D: usize, F, S> {
    particles: Particles<D>,
    n_real: usize,
    ghosts: GhostMap,
    thermo: Thermo,
    state: IntegratorState<D>,
    formulation: F,
    search: VerletList<D, S>,
    domain: Domain<D>,
    materials: Materials,
    walls: Vec<ReflectingWall>,
    forces: Vec<Box<dyn BodyForce<D>>>,
    inflows: Vec<Inflow<D>>,
    outflows: Vec<Outflow>,
    frozen: Vec<sph_core::MaterialId>,
    config: IntegratorConfig,
    rebuilds: usize,
    /// Factor on the step size while a rejected step is retried (1 otherwise; spec §4.1).
    dt_multiplier: f64,
    /// Step attempts rejected and retried with a smaller Δt, over the run.
    retried_steps: u64,
    /// After a restore, the leapfrog must rebuild the derived fields of the last evaluation's
    /// state before its first kick.
    refresh_eval_state: bool,
    times: PhaseTimes,
    /// Reusable buffers, so that a step allocates nothing per particle: the start-of-step
    /// copy of the real particles (the RK2 base, and what a failed step is rolled back to),
    /// the derivative buffer the next evaluation writes into (swapped with the state's on
    /// success, so a failed evaluation leaves the last good derivatives untouched), the
    /// compatible du/dt output, and the compatible pass's velocities extended to the ghosts.
    scratch: Scratch<D>,
}

/// See [`Simulation`]'s `scratch` field.
#[derive(Default)]
struct Scratch<const D: usize> {
    base: StepStart<D>,
    derivs: Derivatives<D>,
    dudt: Vec<f64>,
    v: Vec<Vector<D>>,
    /// Leapfrog: the new evaluation's v and u are written here and only become the state's
    /// once the step has passed the end-of-step check (a rejected step leaves the state's).
    v_eval: Vec<Vector<D>>,
    u_eval: Vec<f64>,
    /// What `Formulation::begin_step` saved of the formulation's state at the start of the
    /// step (a full copy by default, nothing for classic SPH), what `undo_step` gets after a
    /// failed step; reused from step to step.
    formulation_state: Vec<f64>,
}

/// The fields of the real particles that a step changes, copied at its start: the RK2 start
/// state, and what a failed step is rolled back to. Masses, materials and ids are not copied
/// (a step changes none of them), which keeps this copy at 7 (2-D) or 9 (3-D) numbers per
/// particle instead of a whole particle set's 9 or 11 (docs/performance.md, fourteenth
/// session). RK2 stores the start-of-step summation density in `rho`: a failed step then
/// restores that density, which the retried step's summation gives again bit for bit.
#[derive(Debug, Clone, Default)]
struct StepStart<const D: usize> {
    pos: Vec<Vector<D>>,
    vel: Vec<Vector<D>>,
    rho: Vec<f64>,
    u: Vec<f64>,
    h: Vec<f64>,
    stress: Option<Vec<SymTensor<D>>>,
    plastic_strain: Option<Vec<f64>>,
}

impl<const D: usize> StepStart<D> {
    /// Copy the first `n` particles' evolving fields, reusing the storage.
    fn copy_from(&mut self, p: &Particles<D>, n: usize) {
        fn fill<T: Copy>(dst: &mut Vec<T>, src: &[T]) {
            dst.clear();
            dst.extend_from_slice(src);
        }
        fill(&mut self.pos, &p.pos()[..n]);
        fill(&mut self.vel, &p.vel()[..n]);
        fill(&mut self.rho, &p.rho()[..n]);
        fill(&mut self.u, &p.u()[..n]);
        fill(&mut self.h, &p.h()[..n]);
        match p.stress() {
            Some(src) => fill(self.stress.get_or_insert_with(Vec::new), &src[..n]),
            None => self.stress = None,
        }
        match p.plastic_strain() {
            Some(src) => fill(self.plastic_strain.get_or_insert_with(Vec::new), &src[..n]),
            None => self.plastic_strain = None,
        }
    }

    fn len(&self) -> usize {
        self.pos.len()
    }

    /// Heap bytes held (capacities).
    fn bytes(&self) -> usize {
        let v = std::mem::size_of::<Vector<D>>();
        v * (self.pos.capacity() + self.vel.capacity())
            + 8 * (self.rho.capacity() + self.u.capacity() + self.h.capacity())
            + self
                .stress
                .as_ref()
                .map_or(0, |s| s.capacity() * std::mem::size_of::<SymTensor<D>>())
            + self.plastic_strain.as_ref().map_or(0, |e| 8 * e.capacity())
    }
}

impl<const D: usize, F: Formulation<D>, S: NeighborSearch<D>> Simulation<D, F, S>
where
    Dim<D>: Dimension<D>,
{
    /// A simulation of `particles` (all real). Checks the particles and the configuration.
    pub fn new(
        particles: Particles<D>,
        materials: Materials,
        domain: Domain<D>,
        formulation: F,
        search: S,
        config: IntegratorConfig,
    ) -> Result<Self, IntegratorError> {
        let bad = |key, value, allowed| {
            Err(IntegratorError::Config {
                key,
                value,
                allowed,
            })
        };
        if !(config.cfl > 0.0 && config.cfl <= 1.0) {
            return bad("cfl", config.cfl, "(0, 1]");
        }
        if !(config.dt_growth >= 1.0) || !config.dt_growth.is_finite() {
            return bad("dt_growth", config.dt_growth, "[1, inf)");
        }
        if !(config.dt_min >= 0.0) || !(config.dt_max > config.dt_min) {
            return bad("dt_max", config.dt_max, "(dt_min, inf]");
        }
        if !(config.dt_initial > 0.0) {
            return bad("dt_initial", config.dt_initial, "(0, inf]");
        }
        if !(config.skin_fraction >= 0.0 && config.skin_fraction.is_finite()) {
            return bad("skin_fraction", config.skin_fraction, "[0, inf)");
        }
        if !(config.negative_energy_tolerance >= 0.0
            && config.negative_energy_tolerance.is_finite())
        {
            return bad(
                "negative_energy_tolerance",
                config.negative_energy_tolerance,
                "[0, inf)",
            );
        }
        if config.step_retries > 50 {
            return bad("step_retries", f64::from(config.step_retries), "[0, 50]");
        }
        if !(0.0..=1.0).contains(&config.dt_check_fraction) {
            return bad("dt_check_fraction", config.dt_check_fraction, "[0, 1]");
        }
        particles.validate().map_err(|e| IntegratorError::Hydro {
            step: 0,
            time: 0.0,
            source: e.into(),
        })?;
        materials
            .check_ids(particles.material())
            .map_err(|e| IntegratorError::Hydro {
                step: 0,
                time: 0.0,
                source: e.into(),
            })?;
        let n = particles.len();
        let extent = formulation.kernel_extent();
        let h_max = particles.h().iter().copied().fold(0.0, f64::max);
        let skin = config.skin_fraction * extent * h_max;
        let search = VerletList::new(search, skin).map_err(|e| IntegratorError::Neighbors {
            step: 0,
            time: 0.0,
            source: e,
        })?;
        Ok(Self {
            particles,
            n_real: n,
            ghosts: GhostMap::default(),
            thermo: Thermo::default(),
            state: IntegratorState {
                time: 0.0,
                step: 0,
                dt_last: config.dt_initial,
                derivs: Derivatives::zeros(n),
                dudt_used: vec![0.0; n],
                v_eval: Vec::new(),
                u_eval: Vec::new(),
                formulation: Vec::new(),
                initialized: false,
            },
            formulation,
            search,
            domain,
            materials,
            walls: Vec::new(),
            forces: Vec::new(),
            inflows: Vec::new(),
            outflows: Vec::new(),
            frozen: Vec::new(),
            config,
            rebuilds: 0,
            dt_multiplier: 1.0,
            retried_steps: 0,
            refresh_eval_state: false,
            times: PhaseTimes::default(),
            scratch: Scratch::default(),
        })
    }

    /// Add a reflecting wall (mirror ghosts).
    pub fn add_wall(&mut self, wall: ReflectingWall) {
        self.walls.push(wall);
    }

    /// Add an inflow plane; its buffer is filled now.
    pub fn add_inflow(&mut self, mut inflow: Inflow<D>) {
        let new = inflow.initial_particles();
        self.inflows.push(inflow);
        self.add_particles(new);
    }

    /// Add an outflow plane.
    pub fn add_outflow(&mut self, outflow: Outflow) {
        self.outflows.push(outflow);
    }

    /// Freeze every particle of a material: it keeps its position and state but still acts on
    /// its neighbours (rigid walls, pistons at rest, fixed supports).
    pub fn freeze_material(&mut self, material: sph_core::MaterialId) {
        self.frozen.push(material);
    }

    /// Append real particles (inflow) and grow every per-particle array with them.
    fn add_particles(&mut self, new: Vec<sph_core::ParticleInit<D>>) {
        if new.is_empty() {
            return;
        }
        self.particles.truncate(self.n_real);
        let added = new.len();
        let keep = vec![true; self.n_real];
        let leapfrog = self.keeps_eval_state();
        for p in new {
            let v = p.vel;
            let u = p.u;
            self.particles.push(p);
            let st = &mut self.state;
            if st.initialized {
                push_zero_derivative(&mut st.derivs, v);
                st.dudt_used.push(0.0);
                if leapfrog {
                    st.v_eval.push(v);
                    st.u_eval.push(u);
                }
            }
        }
        if self.state.initialized {
            let n = self.n_real + added;
            let h = self.particles.h()[self.n_real..n].to_vec();
            self.state.derivs.h_ideal[self.n_real..n].copy_from_slice(&h);
        }
        self.formulation.particles_changed(&keep, added);
        self.n_real += added;
        self.refresh_eval_state = true;
    }

    /// Remove the real particles whose `keep` flag is false (outflow).
    fn remove_particles(&mut self, keep: &[bool]) {
        if keep.iter().all(|&k| k) {
            return;
        }
        self.particles.truncate(self.n_real);
        self.particles
            .retain(keep)
            .expect("keep has one flag per real particle");
        let st = &mut self.state;
        if st.initialized {
            retain_derivatives(&mut st.derivs, keep);
            retain_vec(&mut st.dudt_used, keep);
            retain_vec(&mut st.v_eval, keep);
            retain_vec(&mut st.u_eval, keep);
        }
        self.formulation.particles_changed(keep, 0);
        self.n_real = self.particles.len();
        self.refresh_eval_state = true;
    }

    /// The prescribed velocity of a constrained particle: frozen materials (zero), particles
    /// in an inflow buffer (the inflow velocity) and particles past an outflow plane (their
    /// own velocity: they coast out without feeling the truncated support at the far edge).
    fn constraint(&self, i: usize) -> Option<Vector<D>> {
        let p = &self.particles;
        if self.frozen.contains(&p.material()[i]) {
            return Some(Vector::<D>::zeros());
        }
        let x = &p.pos()[i];
        if let Some(f) = self.inflows.iter().find(|f| f.in_buffer(x)) {
            return Some(f.velocity());
        }
        if self.outflows.iter().any(|o| o.beyond(x)) {
            return Some(p.vel()[i]);
        }
        None
    }

    fn has_constraints(&self) -> bool {
        !(self.frozen.is_empty() && self.inflows.is_empty() && self.outflows.is_empty())
    }

    /// Override the derivatives of constrained particles: they move at the prescribed
    /// velocity and keep their state.
    fn constrain(&self, d: &mut Derivatives<D>) {
        if !self.has_constraints() {
            return;
        }
        for i in 0..self.n_real {
            if let Some(v) = self.constraint(i) {
                d.dvdt[i] = Vector::<D>::zeros();
                d.dxdt[i] = v;
                d.dudt[i] = 0.0;
                d.drhodt[i] = 0.0;
                d.h_ideal[i] = self.particles.h()[i];
                if let Some(s) = d.dsdt.as_mut() {
                    s[i] = SymTensor::zeros();
                }
            }
        }
    }

    /// After a step: remove particles past the outflow planes, create inflow layers.
    fn open_boundaries(&mut self, dt: f64) {
        if !self.outflows.is_empty() {
            let keep: Vec<bool> = self.particles.pos()[..self.n_real]
                .iter()
                .map(|x| !self.outflows.iter().any(|o| o.gone(x)))
                .collect();
            self.remove_particles(&keep);
        }
        if !self.inflows.is_empty() {
            let mut new = Vec::new();
            for f in &mut self.inflows {
                new.extend(f.advance(dt));
            }
            self.add_particles(new);
        }
    }

    /// Add a body force. Fails with [`IntegratorError::NotCompiled`] when the crate was
    /// built without its `body-forces` feature (the force loop is then compiled out).
    pub fn add_body_force(&mut self, force: Box<dyn BodyForce<D>>) -> Result<(), IntegratorError> {
        if !BODY_FORCES {
            return Err(IntegratorError::NotCompiled {
                what: "body forces (gravity)",
                feature: "body-forces",
            });
        }
        self.forces.push(force);
        Ok(())
    }

    /// Simulation time.
    pub fn time(&self) -> f64 {
        self.state.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.state.step
    }

    /// Number of real particles.
    pub fn n_real(&self) -> usize {
        self.n_real
    }

    /// All particles; entries `n_real()..` are boundary ghosts.
    pub fn particles(&self) -> &Particles<D> {
        &self.particles
    }

    /// The time and the real particles' positions, velocities, densities, specific energies
    /// and smoothing lengths as bits: two runs are bitwise the same exactly when these are
    /// equal (what the determinism and restart checks compare).
    pub fn state_bits(&self) -> Vec<u64> {
        let p = &self.particles;
        let mut out = vec![self.state.time.to_bits()];
        for i in 0..self.n_real {
            out.extend(p.pos()[i].iter().map(|x| x.to_bits()));
            out.extend(p.vel()[i].iter().map(|x| x.to_bits()));
            out.extend([p.rho()[i].to_bits(), p.u()[i].to_bits(), p.h()[i].to_bits()]);
        }
        out
    }

    /// The real particles only (a copy without ghosts).
    pub fn real_particles(&self) -> Particles<D> {
        let mut p = self.particles.clone();
        p.truncate(self.n_real);
        p
    }

    /// Materials.
    pub fn materials(&self) -> &Materials {
        &self.materials
    }

    /// The formulation.
    pub fn formulation(&self) -> &F {
        &self.formulation
    }

    /// The domain.
    pub fn domain(&self) -> &Domain<D> {
        &self.domain
    }

    /// Derivatives of the last accepted evaluation. Under RK2, after a rejected step their
    /// `dudt` holds scratch: that raw du/dt only weights its own step's compatible pass, and
    /// its buffer is reused for the next step's compatible du/dt (nothing reads it later).
    pub fn derivatives(&self) -> &Derivatives<D> {
        &self.state.derivs
    }

    /// Wall time per phase so far.
    pub fn phase_times(&self) -> &PhaseTimes {
        &self.times
    }

    /// The neighbour table of the last build (real and ghost particles).
    pub fn neighbor_list(&self) -> &sph_neighbors::NeighborList {
        self.search.list()
    }

    /// Heap bytes of the simulation's own per-particle arrays, by part (capacities where the
    /// arrays are the simulation's, lengths for the particle set and the neighbour table):
    /// `"particles"` (real and ghost), `"integrator"` (the last derivatives, du/dt, the copy
    /// of the formulation state a failed step restores, the leapfrog copies and the reusable
    /// step buffers), `"thermo"` (pressure, sound speed),
    /// `"neighbour table"` and `"search"` (the Verlet list's reference positions and smoothing
    /// lengths, from their documented layout; the radii are computed where the search needs
    /// them, and R + skin exists only during a rebuild). The formulation's own
    /// arrays are not included (the formulation trait does not report them).
    pub fn memory_bytes(&self) -> Vec<(&'static str, usize)> {
        let v = std::mem::size_of::<Vector<D>>();
        let derivs = |d: &Derivatives<D>| {
            v * (d.dvdt.capacity() + d.dxdt.capacity())
                + 8 * (d.dudt.capacity()
                    + d.drhodt.capacity()
                    + d.h_ideal.capacity()
                    + d.max_q.capacity()
                    + d.max_vij.capacity()
                    + d.div_v.capacity())
                + d.dsdt
                    .as_ref()
                    .map_or(0, |s| s.capacity() * std::mem::size_of::<SymTensor<D>>())
        };
        let st = &self.state;
        let sc = &self.scratch;
        let integrator = derivs(&st.derivs)
            + derivs(&sc.derivs)
            + 8 * (st.dudt_used.capacity()
                + st.u_eval.capacity()
                + sc.dudt.capacity()
                + sc.u_eval.capacity()
                + sc.formulation_state.capacity())
            + v * (st.v_eval.capacity() + sc.v.capacity() + sc.v_eval.capacity())
            + sc.base.bytes()
            + 5 * self.ghosts.len();
        let n = self.particles.len();
        vec![
            ("particles", n * self.particles.bytes_per_particle()),
            ("integrator", integrator),
            (
                "thermo",
                8 * (self.thermo.pressure.capacity() + self.thermo.sound_speed.capacity()),
            ),
            ("neighbour table", self.search.list().table_bytes()),
            ("search", n * (v + 8)),
        ]
    }

    /// Number of neighbour-table builds so far.
    pub fn neighbor_builds(&self) -> usize {
        self.rebuilds
    }

    /// Pressure and sound speed of the current state of the real particles (evaluated from
    /// the EOS now, without touching the formulation's internal state).
    pub fn output_thermo(&self) -> Result<Thermo, IntegratorError> {
        let n = self.n_real;
        let mut t = Thermo::default();
        t.resize(n);
        evaluate_eos(
            &self.particles,
            &self.materials,
            n,
            &mut t.pressure,
            &mut t.sound_speed,
        )
        .map_err(|e| self.hydro_err(e))?;
        Ok(t)
    }

    /// Total energy Σ m (½v² + u + φ) of the real particles (deterministic sum).
    pub fn total_energy(&self) -> f64 {
        let p = &self.particles;
        let e: Vec<f64> = (0..self.n_real)
            .map(|i| {
                let pot: f64 = self.forces.iter().map(|f| f.potential(&p.pos()[i])).sum();
                p.mass()[i] * (0.5 * p.vel()[i].norm_squared() + p.u()[i] + pot)
            })
            .collect();
        sph_core::deterministic_sum(&e)
    }

    /// Total linear momentum of the real particles (deterministic sum).
    pub fn total_momentum(&self) -> Vector<D> {
        let p = &self.particles;
        Vector::<D>::from_fn(|a, _| {
            let c: Vec<f64> = (0..self.n_real)
                .map(|i| p.mass()[i] * p.vel()[i][a])
                .collect();
            sph_core::deterministic_sum(&c)
        })
    }

    /// A copy of everything a bitwise restart needs.
    pub fn checkpoint(&self) -> (Particles<D>, IntegratorState<D>) {
        let mut st = self.state.clone();
        st.formulation = self.formulation.save_state();
        (self.real_particles(), st)
    }

    /// Restore a checkpoint taken from a simulation built with the same scene.
    pub fn restore(
        &mut self,
        particles: Particles<D>,
        state: IntegratorState<D>,
    ) -> Result<(), IntegratorError> {
        if state.derivs.len() != particles.len() && state.initialized {
            return Err(IntegratorError::Checkpoint(format!(
                "{} particles but derivatives for {}",
                particles.len(),
                state.derivs.len()
            )));
        }
        self.formulation
            .restore_state(&state.formulation)
            .map_err(|e| self.hydro_err(e))?;
        self.n_real = particles.len();
        self.particles = particles;
        self.state = state;
        self.search.invalidate();
        self.refresh_eval_state = true;
        Ok(())
    }

    fn hydro_err(&self, source: HydroError) -> IntegratorError {
        IntegratorError::Hydro {
            step: self.state.step,
            time: self.state.time,
            source,
        }
    }

    /// Rebuild the mirror ghosts of every wall from the real particles (and from earlier
    /// walls' ghosts, which gives corner images).
    fn rebuild_ghosts(&mut self) {
        self.particles.truncate(self.n_real);
        self.ghosts.owner.clear();
        self.ghosts.flip.clear();
        if self.walls.is_empty() {
            return;
        }
        let extent = self.formulation.kernel_extent();
        let skin = self.search.skin();
        for w in &self.walls {
            let n_now = self.particles.len();
            for k in 0..n_now {
                let x = self.particles.pos()[k];
                let reach = extent * self.particles.h()[k] + skin;
                if w.distance(&x) < reach {
                    let (owner, flip) = if k < self.n_real {
                        (k as u32, 0u8)
                    } else {
                        (
                            self.ghosts.owner[k - self.n_real],
                            self.ghosts.flip[k - self.n_real],
                        )
                    };
                    let mut v = self.particles.vel()[k];
                    v[w.axis] = -v[w.axis];
                    self.particles.push_image(k, w.mirror(&x), v);
                    self.ghosts.owner.push(owner);
                    self.ghosts.flip.push(flip ^ (1 << w.axis));
                }
            }
        }
    }

    fn update_neighbors(&mut self) -> Result<bool, IntegratorError> {
        // Support radii R = κ h, computed where the search needs them (no array of them).
        let extent = self.formulation.kernel_extent();
        let rebuilt = self
            .search
            .update_scaled(
                self.particles.pos(),
                self.particles.h(),
                extent,
                &self.domain,
            )
            .map_err(|source| IntegratorError::Neighbors {
                step: self.state.step,
                time: self.state.time,
                source,
            })?;
        if rebuilt {
            // Ascending rows make every pair sum independent of when the (skin) table was
            // built, which a bitwise restart needs.
            self.search.list_mut().sort_rows();
            self.rebuilds += 1;
        }
        Ok(rebuilt)
    }

    fn system(&self) -> HydroSystem<'_, D> {
        system!(self)
    }

    /// Ghosts, neighbours, start-of-step summations and derived fields for the current state.
    fn prepare(&mut self, summations: bool) -> Result<usize, IntegratorError> {
        self.prepare_with(summations, true)
    }

    /// As [`Self::prepare`]; `full_aux = false` recomputes only pressure and sound speed.
    fn prepare_with(&mut self, summations: bool, full_aux: bool) -> Result<usize, IntegratorError> {
        let t = Instant::now();
        self.rebuild_ghosts();
        let mut rebuilt = self.update_neighbors()? as usize;
        self.times.neighbors += t.elapsed().as_secs_f64();
        if summations {
            let t = Instant::now();
            let mut rho = self.particles.rho().to_vec();
            let r = self.formulation.pre_step(&system!(self), &mut rho);
            r.map_err(|e| self.hydro_err(e))?;
            // Constrained particles keep their prescribed density.
            if self.has_constraints() {
                for (i, r) in rho.iter_mut().enumerate().take(self.n_real) {
                    if self.constraint(i).is_some() {
                        *r = self.particles.rho()[i];
                    }
                }
            }
            self.particles.rho_mut()[..self.n_real].copy_from_slice(&rho[..self.n_real]);
            self.times.summation += t.elapsed().as_secs_f64();
            let t = Instant::now();
            self.rebuild_ghosts();
            rebuilt += self.update_neighbors()? as usize;
            self.times.neighbors += t.elapsed().as_secs_f64();
        }
        let t = Instant::now();
        let r = if full_aux {
            self.formulation
                .update_aux(&system!(self), &mut self.thermo)
        } else {
            self.formulation
                .update_thermo(&system!(self), &mut self.thermo)
        };
        r.map_err(|e| self.hydro_err(e))?;
        self.times.aux += t.elapsed().as_secs_f64();
        Ok(rebuilt)
    }

    fn evaluate(&mut self, out: &mut Derivatives<D>) -> Result<(), IntegratorError> {
        let t = Instant::now();
        let r = self.formulation.evaluate(&system!(self), &self.thermo, out);
        self.times.evaluate += t.elapsed().as_secs_f64();
        r.map_err(|e| self.hydro_err(e))?;
        // `BODY_FORCES` is a constant: without the feature this loop is not in the binary.
        for f in self.forces.iter().filter(|_| BODY_FORCES) {
            f.add_acceleration(&self.particles, self.state.time, &mut out.dvdt);
        }
        self.constrain(out);
        Ok(())
    }

    /// Compatible du/dt with time-centred velocities `v_c(i)` of the real particles, into
    /// `out` (resized to the real particles). (Computing RK2's v0 + a Δt/2 where the pass
    /// reads it instead of into this array saves 2–3 numbers per particle but made the
    /// compatible pass ~55 % slower, classic SPH 2-D, 2026-12-20: not done.)
    fn compatible(
        &mut self,
        v_c: impl Fn(usize) -> Vector<D> + Sync,
        dudt0: &mut Vec<f64>,
        out: &mut Vec<f64>,
    ) {
        let t = Instant::now();
        let n = self.particles.len();
        let n_real = self.n_real;
        let mut v = std::mem::take(&mut self.scratch.v);
        v.resize(n, Vector::<D>::zeros());
        v[..n_real]
            .par_iter_mut()
            .with_min_len(1024)
            .enumerate()
            .for_each(|(i, x)| *x = v_c(i));
        self.ghosts.copy_vector(n_real, &mut v);
        // du/dt⁰ extended to the ghosts in place (and cut back after the pass): no copy of
        // it per step.
        dudt0.truncate(n_real);
        dudt0.resize(n, 0.0);
        self.ghosts.copy_scalar(n_real, dudt0);
        out.resize(n_real, 0.0);
        self.formulation
            .compatible_dudt(&self.system(), &self.thermo, &v, dudt0, out);
        dudt0.truncate(n_real);
        self.scratch.v = v;
        // Constrained particles keep their energy.
        if self.has_constraints() {
            for (i, du) in out.iter_mut().enumerate() {
                if self.constraint(i).is_some() {
                    *du = 0.0;
                }
            }
        }
        self.times.compatible += t.elapsed().as_secs_f64();
    }

    fn enforce_boundaries(&mut self) {
        let n = self.n_real;
        let f = self.particles.fields_mut();
        for w in &self.walls {
            for i in 0..n {
                w.enforce(&mut f.pos[i], &mut f.vel[i]);
            }
        }
        if self.domain.any_periodic() {
            for x in f.pos[..n].iter_mut() {
                *x = self.domain.wrap(x);
            }
        }
    }

    /// Iterate the ideal smoothing length to convergence (≤ 50 iterations, relative change
    /// below 1e-4, spec §5.3) and evaluate the initial derivatives.
    pub fn initialize(&mut self) -> Result<(), IntegratorError> {
        self.enforce_boundaries();
        let mut d = Derivatives::zeros(self.n_real);
        for _ in 0..50 {
            self.prepare(true)?;
            self.evaluate(&mut d)?;
            let h = &mut self.particles.h_mut()[..self.n_real];
            let change = h
                .iter()
                .zip(&d.h_ideal)
                .map(|(a, b)| ((b - a) / a).abs())
                .fold(0.0, f64::max);
            h.copy_from_slice(&d.h_ideal);
            if change < 1e-4 {
                break;
            }
        }
        self.search.invalidate();
        self.prepare(true)?;
        self.evaluate(&mut d)?;
        self.state.dudt_used = d.dudt.clone();
        if self.keeps_eval_state() {
            self.state.v_eval = self.particles.vel()[..self.n_real].to_vec();
            self.state.u_eval = self.particles.u()[..self.n_real].to_vec();
        }
        self.state.derivs = d;
        self.state.initialized = true;
        Ok(())
    }

    fn choose_dt(&self, t_stop: f64) -> Result<(f64, DtVote), IntegratorError> {
        let vote = self.formulation.dt_vote(
            &self.system(),
            &self.thermo,
            &self.state.derivs,
            self.config.cfl,
        );
        // A retry halves the step that the growth and dt_max limits allow, so each retry is
        // shorter than the last. (The reference code scales the vote before the growth
        // limit, spec §4.3, where a vote far above the growth limit would leave Δt unchanged.)
        let mut dt = self.dt_multiplier
            * vote
                .dt
                .min(self.config.dt_growth * self.state.dt_last)
                .min(self.config.dt_max);
        let remaining = t_stop - self.state.time;
        if remaining < dt {
            dt = remaining;
        } else if remaining < 2.0 * dt {
            // Two even steps instead of a long one and a sliver.
            dt = 0.5 * remaining;
        }
        if !(dt > 0.0) || (dt < self.config.dt_min && dt < remaining) {
            return Err(IntegratorError::TimeStepCollapse {
                step: self.state.step,
                time: self.state.time,
                dt,
                dt_min: self.config.dt_min,
                reason: vote.reason,
                particle: vote.particle,
            });
        }
        Ok((dt, vote))
    }

    /// The mid-step time-step check ([`IntegratorConfig::dt_check_fraction`]) of a step of
    /// size `dt` whose evaluation gave `derivs` (with the current thermo).
    fn dt_check(&self, dt: f64, derivs: &Derivatives<D>) -> Result<(), IntegratorError> {
        let fraction = self.config.dt_check_fraction;
        if fraction == 0.0 {
            return Ok(());
        }
        let vote = self
            .formulation
            .dt_vote(&self.system(), &self.thermo, derivs, self.config.cfl);
        if vote.dt < fraction * dt {
            return Err(IntegratorError::DtCheck {
                step: self.state.step,
                time: self.state.time,
                dt,
                vote: vote.dt,
                fraction,
                reason: vote.reason,
                particle: vote.particle,
            });
        }
        Ok(())
    }

    /// Advance by one step, not past `t_stop`. On error the state is left as it was at the
    /// start of the step (the last good state), so the caller can write a checkpoint.
    ///
    /// A step rejected for its state is retried from the same start with Δt halved, up to
    /// [`IntegratorConfig::step_retries`] times (spec §4.1); the attempts are deterministic,
    /// so a restarted run retries exactly as the uninterrupted one.
    pub fn step(&mut self, t_stop: f64) -> Result<StepInfo, IntegratorError> {
        if !self.state.initialized {
            self.initialize()?;
        }
        let mut retries = 0;
        loop {
            self.dt_multiplier = 0.5f64.powi(retries as i32);
            let r = self.attempt_step(t_stop);
            self.dt_multiplier = 1.0;
            match r {
                Err(e) if retries < self.config.step_retries && rejected_state(&e) => {
                    retries += 1;
                    self.retried_steps += 1;
                }
                r => return r.map(|info| StepInfo { retries, ..info }),
            }
        }
    }

    /// Step attempts rejected for their state and retried with a shorter step, so far.
    pub fn retried_steps(&self) -> u64 {
        self.retried_steps
    }

    /// One attempt at a step with the current Δt multiplier; on error the state is rolled
    /// back to the start of the step.
    fn attempt_step(&mut self, t_stop: f64) -> Result<StepInfo, IntegratorError> {
        let t = Instant::now();
        let before = self.times.total();
        // What a failed step must undo: the particles (copied into the reusable base buffer,
        // which is also the RK2 start state) and the formulation's private state. The
        // integrator state is only replaced once a step has succeeded.
        let mut base = std::mem::take(&mut self.scratch.base);
        base.copy_from(&self.particles, self.n_real);
        let mut saved_formulation = std::mem::take(&mut self.scratch.formulation_state);
        // RK2's compatible pass follows its own evaluation, so a failed step need only give
        // back what the next evaluation reads; leapfrog's first kick repeats the last
        // evaluation's pair terms before a new evaluation, which needs everything.
        let scope = match self.config.kind {
            IntegratorKind::Rk2 => UndoScope::NextEvaluation,
            IntegratorKind::LeapfrogKdk => UndoScope::Full,
        };
        self.formulation.begin_step(&mut saved_formulation, scope);
        let result = match self.config.kind {
            IntegratorKind::Rk2 => self.step_rk2(&mut base, t_stop),
            IntegratorKind::LeapfrogKdk => self.step_kdk(&base, t_stop),
        };
        // Whatever the phases did not account for is the update work. The end-of-step check
        // of the new state runs inside each step function, before the integrator state is
        // committed: a rejected step must leave time, step count and the derivatives the
        // next predictor reads as they were, or its checkpoint would pair the last good
        // particles with the rejected step's integrator state (and a resumed run would not
        // repeat the failure).
        self.times.update += t.elapsed().as_secs_f64() - (self.times.total() - before);
        match result {
            Ok(info) => {
                self.scratch.base = base;
                self.scratch.formulation_state = saved_formulation;
                self.open_boundaries(info.dt);
                Ok(info)
            }
            Err(e) => {
                self.roll_back(&base);
                self.scratch.base = base;
                let undone = self.formulation.undo_step(&saved_formulation);
                self.scratch.formulation_state = saved_formulation;
                self.search.invalidate();
                // The formulation was reset to the last good evaluation: a leapfrog step must
                // rebuild that evaluation's derived fields before its first kick.
                self.refresh_eval_state = true;
                // A formulation that cannot undo the step leaves an inconsistent state: that
                // error, not the step's, is what the caller must see.
                undone.map_err(|u| self.hydro_err(u))?;
                Err(e)
            }
        }
    }

    /// Undo a failed step: the real particles get the fields a step changes back from the
    /// base copy (a step changes neither the particle count, masses, materials nor ids), and
    /// the ghosts are dropped.
    fn roll_back(&mut self, base: &StepStart<D>) {
        let n = base.len();
        self.n_real = n;
        self.particles.truncate(n);
        let f = self.particles.fields_mut();
        f.pos.copy_from_slice(&base.pos);
        f.vel.copy_from_slice(&base.vel);
        f.rho.copy_from_slice(&base.rho);
        f.u.copy_from_slice(&base.u);
        f.h.copy_from_slice(&base.h);
        if let (Some(s), Some(s0)) = (f.stress, base.stress.as_deref()) {
            s.copy_from_slice(s0);
        }
        if let (Some(e), Some(e0)) = (f.plastic_strain, base.plastic_strain.as_deref()) {
            e.copy_from_slice(e0);
        }
    }

    fn check_state(&mut self) -> Result<(), IntegratorError> {
        let p = &self.particles;
        // The common case (every particle fine) is one parallel scan; the first bad particle,
        // if any, is then reported by the serial loop below.
        let fine = |i: usize| {
            p.pos()[i].iter().all(|x| x.is_finite())
                && p.vel()[i].iter().all(|x| x.is_finite())
                && p.u()[i] >= 0.0
                && p.u()[i].is_finite()
                && p.rho()[i] > 0.0
        };
        if (0..self.n_real)
            .into_par_iter()
            .with_min_len(1024)
            .all(fine)
        {
            return Ok(());
        }
        // Some check failed: the serial scan below names the first bad particle. The
        // negative-energy floor scales with the largest specific energy present.
        let u_floor = self.config.negative_energy_tolerance
            * (0..self.n_real)
                .map(|i| p.u()[i] + 0.5 * p.vel()[i].norm_squared())
                .filter(|e| e.is_finite())
                .fold(0.0, f64::max);
        for i in 0..self.n_real {
            let material = || {
                self.materials
                    .name(p.material()[i])
                    .unwrap_or("?")
                    .to_string()
            };
            let bad = |field: &'static str, value: f64| HydroError::NonFinite {
                field,
                index: i,
                id: p.id()[i],
                material: material(),
                value,
            };
            if let Some(x) = p.pos()[i].iter().find(|x| !x.is_finite()) {
                return Err(self.hydro_err(bad("position", *x)));
            }
            if let Some(x) = p.vel()[i].iter().find(|x| !x.is_finite()) {
                return Err(self.hydro_err(bad("velocity", *x)));
            }
            if !p.u()[i].is_finite() {
                return Err(self.hydro_err(bad("specific energy", p.u()[i])));
            }
            // Compatible energy can drive u below zero in a near-vacuum expansion or a
            // start-up overshoot; every built-in EOS is unphysical there, so stop with the
            // particle named rather than continue on a clamped sound speed. Undershoots of
            // cold gas at truncation level (below the tolerance × e_max) pass.
            if p.u()[i] < -u_floor {
                return Err(self.hydro_err(HydroError::NegativeEnergy {
                    index: i,
                    id: p.id()[i],
                    material: material(),
                    value: p.u()[i],
                    position: p.pos()[i].iter().copied().collect(),
                    rho: p.rho()[i],
                    h: p.h()[i],
                }));
            }
            if !(p.rho()[i] > 0.0) {
                return Err(self.hydro_err(HydroError::NonPositive {
                    field: "density",
                    index: i,
                    id: p.id()[i],
                    value: p.rho()[i],
                }));
            }
        }
        Ok(())
    }

    /// Advance the real particles from `base` by `dt` with the rates `d` and the energy rate
    /// `dudt`.
    fn apply(
        &mut self,
        base: &StepStart<D>,
        dt: f64,
        d: &Derivatives<D>,
        dudt: &[f64],
        v_drift: Option<(&[Vector<D>], &[Vector<D>])>,
    ) {
        let n = self.n_real;
        let f = self.particles.fields_mut();
        f.pos[..n].par_iter_mut().enumerate().for_each(|(i, x)| {
            // Leapfrog: the drift velocity plus the evaluation's offset dx/dt − v (XSPH's
            // correction; exactly 0 without XSPH), taken against the velocity of the
            // evaluation that produced dx/dt, not the current one.
            let v = match v_drift {
                Some((v, v_at_eval)) => v[i] + (d.dxdt[i] - v_at_eval[i]),
                None => d.dxdt[i],
            };
            *x = base.pos[i] + v * dt;
        });
        f.vel[..n]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v = base.vel[i] + d.dvdt[i] * dt);
        f.u[..n]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, u)| *u = base.u[i] + dudt[i] * dt);
        f.rho[..n]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, r)| *r = base.rho[i] + d.drhodt[i] * dt);
        f.h[..n].copy_from_slice(&d.h_ideal);
        // Deviatoric stress (spec §6): S ← S⁰ + Δt Ṡ, the 3-D trace removed, then von Mises
        // radial return with the material's μ and Y at the new state. Fluids keep S = 0.
        // Without the `strength` feature the formulations reject solids and this block is
        // compiled out (`STRENGTH` is a constant).
        if let (true, Some(rate), Some(s_out), Some(eps_out), Some(s0), Some(eps0)) = (
            STRENGTH,
            d.dsdt.as_ref(),
            f.stress,
            f.plastic_strain,
            base.stress.as_deref(),
            base.plastic_strain.as_deref(),
        ) {
            let (rho, u, mat) = (&*f.rho, &*f.u, &*f.material);
            let materials = &self.materials;
            s_out[..n]
                .par_iter_mut()
                .zip(eps_out[..n].par_iter_mut())
                .enumerate()
                .for_each(|(i, (s, eps))| {
                    let Ok(m) = materials.get(mat[i]) else { return };
                    match m.strength.as_ref().filter(|st| st.is_solid()) {
                        Some(model) => {
                            let p = m.eos.pressure(rho[i], u[i]);
                            let mut state = StrengthState::new(rho[i], u[i], p);
                            state.plastic_strain = eps0[i];
                            let mu = model.shear_modulus(&state);
                            let y = model.yield_strength(&state);
                            let r = advance_stress(&s0[i], &rate[i], dt, mu, y);
                            *s = r.stress;
                            *eps = eps0[i] + r.plastic_strain_increment;
                        }
                        None => {
                            *s = SymTensor::zeros();
                            *eps = eps0[i];
                        }
                    }
                });
        }
    }

    fn step_rk2(
        &mut self,
        base: &mut StepStart<D>,
        t_stop: f64,
    ) -> Result<StepInfo, IntegratorError> {
        // Start of step: summation density and the pressures the time step needs; the
        // correction factors are recomputed after the predictor, where they are used.
        let mut rebuilt = self.prepare_with(true, false)?;
        let (dt, vote) = self.choose_dt(t_stop)?;
        // The start state is the base copy with the density just summed (the only field the
        // summation changed).
        let n = self.n_real;
        base.rho.copy_from_slice(&self.particles.rho()[..n]);
        let base: &StepStart<D> = base;
        // Predictor: half step with the previous derivatives (spec §4.1 step 3). The state's
        // derivatives and du/dt are only read here; they are replaced once the step succeeds.
        let mut prev = std::mem::take(&mut self.state.derivs);
        let dudt_prev = std::mem::take(&mut self.state.dudt_used);
        let mut mid = std::mem::take(&mut self.scratch.derivs);
        // The previous evaluation's own du/dt was only the weights of its compatible pass, and
        // neither the predictor nor a retry reads it: its buffer takes this step's compatible
        // du/dt (one array fewer than a separate output buffer).
        let mut dudt = std::mem::take(&mut prev.dudt);
        self.apply(base, 0.5 * dt, &prev, &dudt_prev, None);
        self.enforce_boundaries();
        let r = self.prepare(false).and_then(|rb| {
            rebuilt += rb;
            // Mid-point evaluation, into the spare buffer.
            self.evaluate(&mut mid)?;
            self.dt_check(dt, &mid)?;
            // Compatible energy with the time-centred velocity v0 + a Δt/2 (= ½(v0 + v1)).
            if self.config.compatible_energy {
                let (v0, a) = (&base.vel, &mid.dvdt);
                self.compatible(|i| v0[i] + a[i] * (0.5 * dt), &mut mid.dudt, &mut dudt);
            } else {
                dudt.clone_from(&mid.dudt);
            }
            // Corrector: full step from the start state with the mid-point derivatives.
            self.particles.truncate(n);
            self.apply(base, dt, &mid, &dudt, None);
            self.enforce_boundaries();
            self.check_state()
        });
        if let Err(e) = r {
            // Nothing of the integrator state was replaced yet: put the buffers back (the
            // previous evaluation's du/dt buffer now holds scratch, which nothing reads).
            prev.dudt = dudt;
            self.state.derivs = prev;
            self.state.dudt_used = dudt_prev;
            self.scratch.derivs = mid;
            return Err(e);
        }
        self.state.derivs = mid;
        prev.dudt = dudt_prev;
        self.scratch.derivs = prev;
        self.state.dudt_used = dudt;
        self.state.time += dt;
        self.state.step += 1;
        self.state.dt_last = dt;
        Ok(StepInfo {
            dt,
            vote,
            rebuilt_neighbors: rebuilt,
            retries: 0,
        })
    }

    fn step_kdk(&mut self, base: &StepStart<D>, t_stop: f64) -> Result<StepInfo, IntegratorError> {
        // The state holds the synchronised (x_n, v_n, u_n); the last evaluation was made on
        // (x_n, v_eval, u_eval) and the formulation still holds that evaluation's fields.
        if std::mem::take(&mut self.refresh_eval_state) {
            // Recompute pressures, sound speeds and correction factors of the last
            // evaluation's state (positions unchanged since, so the summations give the same
            // bits): the first kick's compatible pass needs exactly those.
            self.swap_eval_state();
            let r = self.prepare(true);
            self.swap_eval_state();
            r?;
        }
        let (dt, vote) = self.choose_dt(t_stop)?;
        let n = self.n_real;
        let mut d = std::mem::take(&mut self.state.derivs);
        let v_n: Vec<Vector<D>> = self.particles.vel()[..n].to_vec();
        let v_h: Vec<Vector<D>> = (0..n).map(|i| v_n[i] + d.dvdt[i] * (0.5 * dt)).collect();
        // Kick 1, compatible with the last evaluation: its state is restored for the pass.
        let mut du1 = Vec::new();
        if self.config.compatible_energy {
            self.swap_eval_state();
            self.compatible(|i| (v_n[i] + v_h[i]) * 0.5, &mut d.dudt, &mut du1);
            self.swap_eval_state();
        } else {
            du1.clone_from(&d.dudt);
        }
        let u_h: Vec<f64> = (0..n).map(|i| base.u[i] + du1[i] * (0.5 * dt)).collect();
        // Drift with the half-step velocity; predicted v, u for the evaluation.
        let v_pred: Vec<Vector<D>> = (0..n).map(|i| v_h[i] + d.dvdt[i] * (0.5 * dt)).collect();
        let du_half: Vec<f64> = du1.iter().map(|x| x * 0.5).collect();
        // The velocities of the evaluation that gave `d` (the state keeps them for leapfrog;
        // the initial evaluation's are the start velocities).
        let v_at_eval = if self.state.v_eval.len() == n {
            std::mem::take(&mut self.state.v_eval)
        } else {
            base.vel.clone()
        };
        self.apply(base, dt, &d, &du1, Some((&v_h, &v_at_eval)));
        self.state.v_eval = v_at_eval;
        {
            let f = self.particles.fields_mut();
            f.vel[..n].copy_from_slice(&v_pred);
            for i in 0..n {
                f.u[i] = u_h[i] + du_half[i] * dt;
            }
        }
        self.enforce_boundaries();
        // The new evaluation goes into the spare buffer: a failure leaves `d` intact.
        let mut next = std::mem::take(&mut self.scratch.derivs);
        let r = self.prepare(true).and_then(|rb| {
            self.evaluate(&mut next)?;
            self.dt_check(dt, &next)?;
            Ok(rb)
        });
        let rebuilt = match r {
            Ok(rb) => rb,
            Err(e) => {
                self.state.derivs = d;
                self.scratch.derivs = next;
                return Err(e);
            }
        };
        // Kick 2 on the new evaluation.
        let v_1: Vec<Vector<D>> = (0..n).map(|i| v_h[i] + next.dvdt[i] * (0.5 * dt)).collect();
        let mut du2 = std::mem::take(&mut self.scratch.dudt);
        if self.config.compatible_energy {
            self.compatible(|i| (v_h[i] + v_1[i]) * 0.5, &mut next.dudt, &mut du2);
        } else {
            du2.clone_from(&next.dudt);
        }
        let mut v_eval = std::mem::take(&mut self.scratch.v_eval);
        v_eval.clear();
        v_eval.extend_from_slice(&self.particles.vel()[..n]);
        let mut u_eval = std::mem::take(&mut self.scratch.u_eval);
        u_eval.clear();
        u_eval.extend_from_slice(&self.particles.u()[..n]);
        {
            let f = self.particles.fields_mut();
            f.vel[..n].copy_from_slice(&v_1);
            for i in 0..n {
                f.u[i] = u_h[i] + du2[i] * (0.5 * dt);
            }
        }
        if let Err(e) = self.check_state() {
            self.scratch.dudt = du2;
            self.scratch.v_eval = v_eval;
            self.scratch.u_eval = u_eval;
            self.state.derivs = d;
            self.scratch.derivs = next;
            return Err(e);
        }
        // Commit: the new buffers become the state's, the old ones the spares.
        std::mem::swap(&mut self.state.v_eval, &mut v_eval);
        std::mem::swap(&mut self.state.u_eval, &mut u_eval);
        std::mem::swap(&mut self.state.dudt_used, &mut du2);
        self.scratch.v_eval = v_eval;
        self.scratch.u_eval = u_eval;
        self.scratch.dudt = du2;
        self.state.derivs = next;
        self.scratch.derivs = d;
        self.state.time += dt;
        self.state.step += 1;
        self.state.dt_last = dt;
        Ok(StepInfo {
            dt,
            vote,
            rebuilt_neighbors: rebuilt,
            retries: 0,
        })
    }

    /// Exchange the current velocities and energies of the real particles with those of the
    /// last evaluation's state, and refresh the ghosts' copies.
    /// True for the integrators that keep the last evaluation's v and u beside the state
    /// (leapfrog KDK's first kick evaluates its compatible pass there); RK2 does not need
    /// them, and not keeping them saves 3 (2-D) or 4 (3-D) numbers per particle.
    fn keeps_eval_state(&self) -> bool {
        self.config.kind == IntegratorKind::LeapfrogKdk
    }

    fn swap_eval_state(&mut self) {
        let n = self.n_real;
        if self.state.v_eval.len() != n {
            return;
        }
        {
            let f = self.particles.fields_mut();
            for i in 0..n {
                std::mem::swap(&mut f.vel[i], &mut self.state.v_eval[i]);
                std::mem::swap(&mut f.u[i], &mut self.state.u_eval[i]);
            }
        }
        // Mirror the swapped velocities onto the ghosts, if the ghosts are there: after a
        // rolled-back step the particles are the real ones only (the next `prepare`
        // rebuilds the ghosts), and mirroring onto them indexed past the end (found by
        // `rejected_steps_undo_classic_sph_exactly_as_a_copy_would`: leapfrog with retries
        // and walls panicked).
        if self.particles.len() != n + self.ghosts.len() {
            return;
        }
        let mut v = self.particles.vel().to_vec();
        self.ghosts.copy_vector(n, &mut v);
        self.particles.vel_mut().copy_from_slice(&v);
    }
}

fn push_zero_derivative<const D: usize>(d: &mut Derivatives<D>, v: Vector<D>) {
    d.dvdt.push(Vector::<D>::zeros());
    d.dudt.push(0.0);
    d.drhodt.push(0.0);
    d.dxdt.push(v);
    d.div_v.push(0.0);
    if let Some(s) = d.dsdt.as_mut() {
        s.push(SymTensor::zeros());
    }
    d.h_ideal.push(0.0);
    d.max_q.push(0.0);
    d.max_vij.push(0.0);
}

fn retain_vec<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
    if v.len() != keep.len() {
        return;
    }
    let mut k = keep.iter();
    v.retain(|_| *k.next().unwrap_or(&true));
}

fn retain_derivatives<const D: usize>(d: &mut Derivatives<D>, keep: &[bool]) {
    retain_vec(&mut d.dvdt, keep);
    retain_vec(&mut d.dudt, keep);
    retain_vec(&mut d.drhodt, keep);
    retain_vec(&mut d.dxdt, keep);
    retain_vec(&mut d.div_v, keep);
    if let Some(s) = d.dsdt.as_mut() {
        retain_vec(s, keep);
    }
    retain_vec(&mut d.h_ideal, keep);
    retain_vec(&mut d.max_q, keep);
    retain_vec(&mut d.max_vij, keep);
}

#[cfg(test)]
mod tests {
    use super::*;
    use fsisph_hydro::{
        AnyViscosity, ClassicSph, LimitedMonaghanGingold, Material, MonaghanGingold, SphConfig,
    };
    use sph_core::{MaterialId, ParticleInit};
    use sph_eos::GammaLawGas;
    use sph_kernels::KernelKind;
    use sph_neighbors::CellList;
    use std::f64::consts::TAU;
    use std::sync::Arc;

    type Sim = Simulation<2, ClassicSph<2, KernelKind, AnyViscosity>, CellList>;

    /// A 16² periodic lattice with a shearing, compressing velocity field (so the viscosity,
    /// its limiter and the Balsara switch are all active), jittered so rows are irregular.
    fn scene(kind: IntegratorKind, pair_cache: bool) -> Sim {
        let mut materials = Materials::new();
        materials
            .add(
                "gas",
                Material::fluid(Arc::new(GammaLawGas::new(1.4).unwrap())),
            )
            .unwrap();
        let n = 16;
        let dx = 1.0 / n as f64;
        let mut p = Particles::<2>::new();
        for j in 0..n {
            for i in 0..n {
                let jit = 0.1 * dx * (((i * 7 + j * 13) % 11) as f64 / 11.0 - 0.5);
                let (x, y) = ((i as f64 + 0.5) * dx + jit, (j as f64 + 0.5) * dx - jit);
                p.push(ParticleInit {
                    pos: Vector::<2>::new(x, y),
                    vel: Vector::<2>::new(
                        0.3 * (TAU * y).sin() + 0.2 * (TAU * x).cos(),
                        0.3 * (TAU * x).sin(),
                    ),
                    mass: dx * dx,
                    rho: 1.0,
                    u: 1.0 + 0.1 * (TAU * x).cos(),
                    h: 3.0 * dx,
                    material: MaterialId(0),
                });
            }
        }
        let mut cfg = SphConfig {
            pair_cache,
            ..SphConfig::default()
        };
        cfg.smoothing.n_per_h = 3.0;
        let q = AnyViscosity::Limited(LimitedMonaghanGingold::new(MonaghanGingold::default(), 3.0));
        let sph = ClassicSph::new(KernelKind::WendlandC4, q, cfg);
        let domain = Domain::periodic(Vector::<2>::new(0.0, 0.0), Vector::<2>::new(1.0, 1.0));
        let config = IntegratorConfig {
            kind,
            ..IntegratorConfig::default()
        };
        Simulation::new(p, materials, domain, sph, CellList::default(), config).unwrap()
    }

    fn run(sim: &mut Sim, steps: usize) {
        for _ in 0..steps {
            sim.step(f64::INFINITY).unwrap();
        }
    }

    /// The pair cache stores exactly the scalars the compatible pass would recompute, so a
    /// run with it is bitwise the run without it, for both integrators, on 1 and 2 threads.
    #[test]
    fn pair_cache_changes_no_bit() {
        for kind in [IntegratorKind::Rk2, IntegratorKind::LeapfrogKdk] {
            let mut reference = scene(kind, false);
            run(&mut reference, 12);
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut cached = scene(kind, true);
                pool.install(|| run(&mut cached, 12));
                assert!(
                    cached.state_bits() == reference.state_bits(),
                    "{kind:?}, {threads} threads"
                );
            }
        }
    }

    /// With the cache on, a run restored from a checkpoint (whose first compatible pass has no
    /// cache and recomputes) continues bitwise as the uninterrupted one.
    #[test]
    fn restart_with_pair_cache_is_bitwise() {
        for kind in [IntegratorKind::Rk2, IntegratorKind::LeapfrogKdk] {
            let mut first = scene(kind, true);
            run(&mut first, 5);
            let (particles, state) = first.checkpoint();
            let mut resumed = scene(kind, true);
            resumed.restore(particles, state).unwrap();
            run(&mut first, 5);
            run(&mut resumed, 5);
            assert!(first.state_bits() == resumed.state_bits(), "{kind:?}");
        }
    }

    /// A step that fails (here: the time step falls below dt_min after the start-of-step
    /// density sum) leaves the state bitwise as it was, and the run continues bitwise as one
    /// that never tried.
    #[test]
    fn a_failed_step_is_rolled_back() {
        for kind in [IntegratorKind::Rk2, IntegratorKind::LeapfrogKdk] {
            let mut sim = scene(kind, true);
            let mut twin = scene(kind, true);
            run(&mut sim, 3);
            run(&mut twin, 3);
            let before = sim.state_bits();
            sim.config.dt_min = 1e9;
            let err = sim.step(f64::INFINITY).unwrap_err();
            assert!(
                matches!(err, IntegratorError::TimeStepCollapse { .. }),
                "{err}"
            );
            assert!(
                sim.state_bits() == before,
                "{kind:?}: state changed by a failed step"
            );
            sim.config.dt_min = 0.0;
            run(&mut sim, 3);
            run(&mut twin, 3);
            assert!(
                sim.state_bits() == twin.state_bits(),
                "{kind:?}: continuation differs"
            );
        }
    }

    /// Compatible energy with the cache: the total energy changes by round-off only
    /// (|ΔE/E| < 1e-13 over 20 steps: ~1e-15 per step, the compatible update's guarantee).
    #[test]
    fn energy_is_conserved_with_the_pair_cache() {
        for kind in [IntegratorKind::Rk2, IntegratorKind::LeapfrogKdk] {
            let mut sim = scene(kind, true);
            sim.initialize().unwrap();
            let e0 = sim.total_energy();
            run(&mut sim, 20);
            let de = (sim.total_energy() - e0).abs() / e0.abs();
            assert!(de < 1e-13, "{kind:?}: |dE/E| = {de:e}");
        }
    }

    /// The memory report covers the per-particle arrays: at least the particle set and the
    /// neighbour table, and every part is non-zero after a step.
    #[test]
    fn memory_report_lists_every_part() {
        let mut sim = scene(IntegratorKind::Rk2, false);
        run(&mut sim, 1);
        let parts = sim.memory_bytes();
        let n = sim.n_real();
        for (name, b) in &parts {
            assert!(*b > 0, "{name} reports 0 bytes");
        }
        let get = |k: &str| parts.iter().find(|p| p.0 == k).unwrap().1;
        assert_eq!(get("particles"), n * sim.particles().bytes_per_particle());
        assert_eq!(get("neighbour table"), sim.neighbor_list().table_bytes());
    }
}

use crate::error::HydroError;
use crate::material::Materials;
use sph_core::{Particles, SymTensor, Tensor, Vector};
use sph_neighbors::{Domain, NeighborList};

/// Ghost (boundary-image) particles: entries `n_real..` of the particle arrays. Ghost k
/// (index `n_real + k`) is an image of real particle `owner[k]`, mirrored across the axes
/// whose bit is set in `flip[k]` (bit a = axis a). Whatever a pair loop would accumulate on a
/// ghost is discarded: loops run over real particles only.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GhostMap {
    /// Owner of each ghost.
    pub owner: Vec<u32>,
    /// Reflection mask of each ghost.
    pub flip: Vec<u8>,
}

impl GhostMap {
    /// Number of ghosts.
    pub fn len(&self) -> usize {
        self.owner.len()
    }

    /// True if there are no ghosts.
    pub fn is_empty(&self) -> bool {
        self.owner.is_empty()
    }

    /// Copy a scalar field from the owners onto the ghosts (`field.len() == n_real + len`).
    pub fn copy_scalar(&self, n_real: usize, field: &mut [f64]) {
        for (k, &o) in self.owner.iter().enumerate() {
            field[n_real + k] = field[o as usize];
        }
    }

    /// Mirror a vector field onto the ghosts: components along flipped axes change sign.
    pub fn copy_vector<const D: usize>(&self, n_real: usize, field: &mut [Vector<D>]) {
        for (k, (&o, &f)) in self.owner.iter().zip(&self.flip).enumerate() {
            let mut v = field[o as usize];
            for a in 0..D {
                if f & (1 << a) != 0 {
                    v[a] = -v[a];
                }
            }
            field[n_real + k] = v;
        }
    }

    /// Mirror a tensor field onto the ghosts: T → R T R with R = diag(±1); component (a, b)
    /// changes sign when exactly one of a, b is a flipped axis.
    pub fn copy_tensor<const D: usize>(&self, n_real: usize, field: &mut [Tensor<D>]) {
        for (k, (&o, &f)) in self.owner.iter().zip(&self.flip).enumerate() {
            let mut t = field[o as usize];
            for a in 0..D {
                for b in 0..D {
                    let sa = f & (1 << a) != 0;
                    let sb = f & (1 << b) != 0;
                    if sa != sb {
                        t[(a, b)] = -t[(a, b)];
                    }
                }
            }
            field[n_real + k] = t;
        }
    }
}

/// Read-only view of the system a formulation evaluates.
#[derive(Debug, Clone, Copy)]
pub struct HydroSystem<'a, const D: usize> {
    /// Particles: real ones first (`0..n_real`), then ghosts.
    pub particles: &'a Particles<D>,
    /// Number of real particles.
    pub n_real: usize,
    /// Ghost owners and reflections.
    pub ghosts: &'a GhostMap,
    /// Neighbour table over all particles (real and ghost).
    pub neighbors: &'a NeighborList,
    /// Periodicity.
    pub domain: &'a Domain<D>,
    /// Materials.
    pub materials: &'a Materials,
}

/// Thermodynamic fields derived from the state (length: real + ghost particles).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Thermo {
    /// Pressure.
    pub pressure: Vec<f64>,
    /// Sound speed.
    pub sound_speed: Vec<f64>,
}

impl Thermo {
    /// Resize to `n` entries (new entries zero).
    pub fn resize(&mut self, n: usize) {
        self.pressure.resize(n, 0.0);
        self.sound_speed.resize(n, 0.0);
    }
}

/// Time derivatives and per-particle diagnostics from one evaluation (real particles only).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Derivatives<const D: usize> {
    /// dv/dt from the hydro (other packages add their own accelerations).
    pub dvdt: Vec<Vector<D>>,
    /// du/dt from the pair loop (the non-compatible form; the compatible update replaces it
    /// at the end of a step and uses it for its weights).
    pub dudt: Vec<f64>,
    /// dρ/dt from continuity.
    pub drhodt: Vec<f64>,
    /// dx/dt (the velocity, or the XSPH velocity).
    pub dxdt: Vec<Vector<D>>,
    /// Velocity divergence ∇·v = tr ∇v of the linearly corrected velocity gradient (the
    /// time-step vote's divergence limit). The full gradient stays with the formulation, which
    /// needs it at the next evaluation anyway ([`Formulation::velocity_gradient`]): keeping a
    /// second copy per derivative set cost D² − 1 numbers per particle twice over (the
    /// integrator holds two sets).
    pub div_v: Vec<f64>,
    /// Deviatoric stress rate, for formulations with strength.
    pub dsdt: Option<Vec<SymTensor<D>>>,
    /// Ideal smoothing length for the next state update (spec §5.3).
    pub h_ideal: Vec<f64>,
    /// Largest viscous pressure Q = ρ e over the particle's pairs (time-step vote).
    pub max_q: Vec<f64>,
    /// Largest |v_ij| over the particle's pairs (time-step vote).
    pub max_vij: Vec<f64>,
}

impl<const D: usize> Derivatives<D> {
    /// Zeroed derivatives for `n` particles.
    pub fn zeros(n: usize) -> Self {
        Self {
            dvdt: vec![Vector::<D>::zeros(); n],
            dudt: vec![0.0; n],
            drhodt: vec![0.0; n],
            dxdt: vec![Vector::<D>::zeros(); n],
            div_v: vec![0.0; n],
            dsdt: None,
            h_ideal: vec![0.0; n],
            max_q: vec![0.0; n],
            max_vij: vec![0.0; n],
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.dvdt.len()
    }

    /// True if empty.
    pub fn is_empty(&self) -> bool {
        self.dvdt.is_empty()
    }
}

/// The winning time-step constraint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DtVote {
    /// Largest stable step (already multiplied by the CFL factor).
    pub dt: f64,
    /// Particle that set it.
    pub particle: usize,
    /// Which criterion ("sound speed", "viscous diffusion", "viscosity", "divergence",
    /// "acceleration", "pair velocity").
    pub reason: &'static str,
}

impl DtVote {
    /// No constraint.
    pub fn unconstrained() -> Self {
        Self {
            dt: f64::INFINITY,
            particle: usize::MAX,
            reason: "none",
        }
    }

    /// The smaller of two votes (ties keep `self`, so the result is order-independent for
    /// distinct particle indices compared in index order).
    pub fn min(self, other: Self) -> Self {
        if other.dt < self.dt || (other.dt == self.dt && other.particle < self.particle) {
            other
        } else {
            self
        }
    }
}

/// What a failed step's [`Formulation::undo_step`] must give back (set by the integrator at
/// [`Formulation::begin_step`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UndoScope {
    /// Everything: afterwards every call behaves exactly as at `begin_step`. Leapfrog needs
    /// it: its first kick repeats the last evaluation's compatible pass, before any new
    /// evaluation, with the pair terms (and so the lagged viscosity fields) that evaluation
    /// used.
    Full,
    /// Everything the next evaluation and the passes after it read: private fields that the
    /// next evaluation replaces before anything reads them (the viscosity's lagged velocity
    /// gradient and Balsara factors, promoted at its start) may be left undefined in between.
    /// Enough for RK2, whose compatible pass follows its own evaluation within the step, and
    /// it lets classic SPH and PSPH keep no spare copy of those fields (40 B per particle in
    /// 2-D, 80 B in 3-D).
    NextEvaluation,
}

/// A hydrodynamics formulation (classic SPH, PSPH, FSISPH).
///
/// One time step (spec §4.1) calls, in order: [`Formulation::pre_step`] (start-of-step
/// summations), [`Formulation::update_aux`] after every state change, [`Formulation::evaluate`]
/// at the mid-point, then [`Formulation::compatible_dudt`] with the time-centred velocities,
/// which must use exactly the pair accelerations of the last `evaluate` so that the total
/// energy is conserved to round-off (Owen 2014).
///
/// ```
/// use fsisph_hydro::{ClassicSph, Formulation, MonaghanGingold, SphConfig};
/// use sph_kernels::WendlandC4;
/// let sph = ClassicSph::<2, _, _>::new(WendlandC4, MonaghanGingold::default(), SphConfig::default());
/// assert_eq!(sph.name(), "sph");
/// assert_eq!(Formulation::<2>::kernel_extent(&sph), 1.0);
/// ```
pub trait Formulation<const D: usize>: Send + Sync {
    /// Short name ("sph", "psph", "fsisph").
    fn name(&self) -> &'static str;

    /// Support radius in units of h of the kernel it uses (for neighbour search).
    fn kernel_extent(&self) -> f64;

    /// Start-of-step work on the state, e.g. summation density: may overwrite `rho` of real
    /// particles. The neighbour table is current.
    fn pre_step(&mut self, sys: &HydroSystem<'_, D>, rho: &mut [f64]) -> Result<(), HydroError>;

    /// Recompute everything derived from the state (pressure, sound speed, correction
    /// factors) for real and ghost particles.
    fn update_aux(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError>;

    /// Recompute only what the time-step vote needs (pressure and sound speed), when the
    /// state will change again before the next evaluation (the start of an RK2 step: its
    /// correction factors would be recomputed after the predictor anyway). The default does
    /// the full [`Formulation::update_aux`].
    fn update_thermo(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        self.update_aux(sys, thermo)
    }

    /// Evaluate the derivatives of the real particles.
    fn evaluate(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        out: &mut Derivatives<D>,
    ) -> Result<(), HydroError>;

    /// Compatible (energy-conserving) du/dt of the real particles: each pair's work
    /// (v_j^½ − v_i^½)·A_ij, with A_ij the pair acceleration of the last `evaluate`, split
    /// between i and j. `v_half` and `dudt0` (the pair-loop du/dt) cover real and ghost
    /// particles.
    fn compatible_dudt(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        v_half: &[Vector<D>],
        dudt0: &[f64],
        out: &mut [f64],
    );

    /// The formulation's private state that later steps depend on (e.g. the lagged velocity
    /// gradient of the viscosity), flattened, for bitwise-identical restarts.
    fn save_state(&self) -> Vec<f64> {
        let mut out = Vec::new();
        self.save_state_into(&mut out);
        out
    }

    /// [`Formulation::save_state`] into `out` (cleared first), reusing its storage: the
    /// integrator saves the state before every step so that a failed step can be undone, and
    /// a fresh vector per step cost its page faults and regrowth copies every step (at 10⁶
    /// particles the copy is ~0.2 GB).
    fn save_state_into(&self, out: &mut Vec<f64>);

    /// Heap bytes held by the formulation's own per-particle and per-pair arrays
    /// (capacities; the memory accounting of docs/performance.md).
    fn memory_bytes(&self) -> usize;

    /// Restore what [`Formulation::save_state`] returned (an empty slice resets to the state of
    /// a fresh formulation).
    fn restore_state(&mut self, data: &[f64]) -> Result<(), HydroError>;

    /// A step that may fail starts: make it undoable by [`Formulation::undo_step`], to the
    /// extent `scope` asks for. The default saves the whole private state into `saved` (its
    /// storage reused from step to step), which serves either scope. A formulation that can
    /// undo one evaluation's changes without a copy (classic SPH and PSPH keep the buffers
    /// their evaluation retires, or under [`UndoScope::NextEvaluation`] nothing at all)
    /// overrides both methods and may leave `saved` empty. The integrators evaluate once per
    /// step.
    fn begin_step(&mut self, saved: &mut Vec<f64>, scope: UndoScope) {
        let _ = scope;
        self.save_state_into(saved);
    }

    /// Undo the last [`Formulation::begin_step`]'s step (`saved` is what it was given), to
    /// the extent of its [`UndoScope`]: with `Full`, afterwards the formulation behaves
    /// exactly as at that call; with `NextEvaluation`, exactly so from its next evaluation on.
    fn undo_step(&mut self, saved: &[f64]) -> Result<(), HydroError> {
        self.restore_state(saved)
    }

    /// Particles were removed (`keep[i] == false` for the old real particle i) and `added`
    /// new ones appended after the survivors (open boundaries). Per-particle private state
    /// must follow. The default resets the private state (as a fresh formulation), which is
    /// correct but loses the lagged fields for one evaluation.
    fn particles_changed(&mut self, keep: &[bool], added: usize) {
        let _ = (keep, added);
        let _ = self.restore_state(&[]);
    }

    /// Largest stable time step for this formulation (CFL factor included).
    fn dt_vote(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        derivs: &Derivatives<D>,
        cfl: f64,
    ) -> DtVote;

    /// The linearly corrected velocity gradient (∇v)_ab = ∂v_a/∂x_b of the real particles from
    /// the last evaluation (its trace is [`Derivatives::div_v`]); empty before the first
    /// evaluation, and for a formulation that keeps none (the default).
    fn velocity_gradient(&self) -> &[Tensor<D>] {
        &[]
    }
}

/// Owen (2014) weights for splitting a pair's work du between i and j: the share of i is
/// max(ε, u̇⁰_i s)/(max(ε, u̇⁰_i s) + max(ε, u̇⁰_j s)), s = sgn(du) (spec §3.1, "Compatible
/// energy"). Symmetric: `owen_weight(b, a, du) = 1 − owen_weight(a, b, du)` up to round-off.
#[inline]
pub fn owen_weight(dudt0_i: f64, dudt0_j: f64, du: f64) -> f64 {
    const EPS: f64 = 1e-50;
    let s = if du >= 0.0 { 1.0 } else { -1.0 };
    let a = (dudt0_i * s).max(EPS);
    let b = (dudt0_j * s).max(EPS);
    a / (a + b)
}

/// A formulation chosen at run time. The dynamic call happens once per pass over the
/// particles, not per pair, so it costs nothing measurable; every method (including the ones
/// with defaults) is forwarded, so a boxed formulation behaves exactly like the concrete one.
impl<const D: usize> Formulation<D> for Box<dyn Formulation<D>> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn kernel_extent(&self) -> f64 {
        (**self).kernel_extent()
    }
    fn pre_step(&mut self, sys: &HydroSystem<'_, D>, rho: &mut [f64]) -> Result<(), HydroError> {
        (**self).pre_step(sys, rho)
    }
    fn update_aux(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        (**self).update_aux(sys, thermo)
    }
    fn update_thermo(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        (**self).update_thermo(sys, thermo)
    }
    fn evaluate(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        out: &mut Derivatives<D>,
    ) -> Result<(), HydroError> {
        (**self).evaluate(sys, thermo, out)
    }
    fn compatible_dudt(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        v_half: &[Vector<D>],
        dudt0: &[f64],
        out: &mut [f64],
    ) {
        (**self).compatible_dudt(sys, thermo, v_half, dudt0, out)
    }
    fn save_state(&self) -> Vec<f64> {
        (**self).save_state()
    }
    fn save_state_into(&self, out: &mut Vec<f64>) {
        (**self).save_state_into(out)
    }
    fn memory_bytes(&self) -> usize {
        (**self).memory_bytes()
    }
    fn restore_state(&mut self, data: &[f64]) -> Result<(), HydroError> {
        (**self).restore_state(data)
    }
    fn begin_step(&mut self, saved: &mut Vec<f64>, scope: UndoScope) {
        (**self).begin_step(saved, scope)
    }
    fn undo_step(&mut self, saved: &[f64]) -> Result<(), HydroError> {
        (**self).undo_step(saved)
    }
    fn particles_changed(&mut self, keep: &[bool], added: usize) {
        (**self).particles_changed(keep, added)
    }
    fn dt_vote(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        derivs: &Derivatives<D>,
        cfl: f64,
    ) -> DtVote {
        (**self).dt_vote(sys, thermo, derivs, cfl)
    }
    fn velocity_gradient(&self) -> &[Tensor<D>] {
        (**self).velocity_gradient()
    }
}

//! The viscosity's lagged velocity gradient and Balsara factors (spec §2.2: the viscosity sees
//! the previous evaluation's ∇v), shared by classic SPH and PSPH, with the undo of a failed
//! step by buffer rotation instead of a state copy per step ([`Formulation::begin_step`]).
//!
//! The evaluation of a step promotes `next` (the last evaluation's gradient) to `lag`. When a
//! step is armed with [`UndoScope::Full`], the promotion rotates (lag, next, spare) → (next,
//! spare, lag) and swaps the Balsara buffers, so the retired fields stay in the spares and
//! [`Lagged::undo`] swaps them back; only the first evaluation after a restore or a particle
//! change (nothing to promote) copies the fields instead. With
//! [`UndoScope::NextEvaluation`] (RK2) the retired lag is not kept: nothing reads `lag` or
//! the Balsara factors between a failed step and the next evaluation, which promotes `next`
//! again and recomputes them, so an undo only puts `next` back and empties the two (no spare
//! buffers: 40 B per particle in 2-D, 80 B in 3-D).
//!
//! [`Formulation::begin_step`]: crate::Formulation::begin_step

use crate::HydroError;
use crate::formulation::{HydroSystem, UndoScope};
use crate::viscosity::{ArtificialViscosity, balsara_factors};
use sph_core::{Dim, Dimension, Tensor};

/// The undo record of the step in progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
enum Undo {
    /// No step in progress: an undo restores the integrator's copy.
    #[default]
    Off,
    /// A step began and nothing has been evaluated yet.
    Armed,
    /// The step's evaluation rotated (lag, next, spare) → (next, spare, lag) and swapped the
    /// Balsara buffers; `n_next` is the length the promoted copy had.
    Rotated { n_next: usize },
    /// The step's evaluation could not rotate and saved a copy instead.
    Copied,
    /// A second evaluation in the same step overwrote what the first one kept.
    Lost,
    /// A [`UndoScope::NextEvaluation`] step began and nothing has been evaluated yet.
    ArmedNext,
    /// The [`UndoScope::NextEvaluation`] step's evaluation promoted `next` (its length
    /// `n_next`) by a swap with `lag`.
    SwappedNext { n_next: usize },
    /// The [`UndoScope::NextEvaluation`] step's evaluation had nothing to promote: `next` was
    /// empty and the evaluation filled it.
    FilledNext,
}

/// What [`Lagged::undo`] leaves to the formulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Undone {
    /// No step was armed: restore the integrator's full copy (`Formulation::restore_state`).
    RestoreSaved,
    /// The fields are as at `begin_step`; drop what the undone evaluation left (caches).
    Done,
}

/// The lagged fields and their undo buffers.
#[derive(Debug, Clone, Default)]
pub(crate) struct Lagged<const D: usize> {
    /// Velocity gradient the viscosity reads (Balsara, limiter): the previous evaluation's,
    /// sized to all particles, ghosts as copies of their owners.
    pub(crate) lag: Vec<Tensor<D>>,
    /// The last evaluation's gradient (real particles), promoted at the next evaluation.
    pub(crate) next: Vec<Tensor<D>>,
    /// Balsara factors from `lag`.
    pub(crate) balsara: Vec<f64>,
    spare: Vec<Tensor<D>>,
    balsara_spare: Vec<f64>,
    undo: Undo,
    /// The fields, for the rare evaluation that cannot rotate; empty otherwise.
    copy: Vec<f64>,
}

impl<const D: usize> Lagged<D>
where
    Dim<D>: Dimension<D>,
{
    /// Heap bytes (capacities).
    pub(crate) fn bytes(&self) -> usize {
        let t = std::mem::size_of::<Tensor<D>>();
        t * (self.lag.capacity() + self.next.capacity() + self.spare.capacity())
            + 8 * (self.balsara.capacity() + self.balsara_spare.capacity() + self.copy.capacity())
    }

    /// Whether spare buffers are held (none after `NextEvaluation` steps).
    #[cfg(test)]
    pub(crate) fn holds_spares(&self) -> bool {
        self.spare.capacity() > 0 || self.balsara_spare.capacity() > 0
    }

    /// Forget any step in progress (after a restore or a particle change the spares no longer
    /// match the particles).
    pub(crate) fn disarm(&mut self) {
        self.undo = Undo::Off;
    }

    /// Empty fields, no step in progress (a fresh formulation).
    pub(crate) fn clear(&mut self) {
        self.lag.clear();
        self.next.clear();
        self.balsara.clear();
        self.undo = Undo::Off;
    }

    /// A step begins: the evaluation keeps what it retires (`Full`), or only what puts
    /// `next` back (`NextEvaluation`); either way the integrator's copy `saved` stays empty.
    pub(crate) fn begin_step(&mut self, saved: &mut Vec<f64>, scope: UndoScope) {
        saved.clear();
        if self.copy.capacity() > 0 {
            // A copy from an earlier step is not needed any more; give its memory back.
            self.copy = Vec::new();
        }
        self.undo = match scope {
            UndoScope::Full => Undo::Armed,
            UndoScope::NextEvaluation => {
                // Spares of earlier full-scope steps are not needed by this kind.
                if self.spare.capacity() > 0 || self.balsara_spare.capacity() > 0 {
                    self.spare = Vec::new();
                    self.balsara_spare = Vec::new();
                }
                Undo::ArmedNext
            }
        };
    }

    /// At the start of an evaluation: `next` becomes `lag` when it holds the last
    /// evaluation's gradient of the real particles (rotating the buffers when a step is
    /// armed); `lag` is then sized to all particles with the ghosts mirrored, and the Balsara
    /// factors are recomputed from it (sound speeds `c`).
    pub(crate) fn promote<Q: ArtificialViscosity<D>>(
        &mut self,
        sys: &HydroSystem<'_, D>,
        viscosity: &Q,
        c: &[f64],
    ) {
        self.swap_in(sys.n_real);
        self.lag.resize(sys.particles.len(), Tensor::<D>::zeros());
        sys.ghosts.copy_tensor(sys.n_real, &mut self.lag);
        balsara_factors(
            viscosity,
            &self.lag,
            c,
            sys.particles.h(),
            &mut self.balsara,
        );
    }

    /// Size `lag` and `balsara` to the current particles, ghosts as copies of their owners
    /// (idempotent: real entries are untouched), so that a compatible pass before the next
    /// evaluation can read every particle.
    pub(crate) fn fit(&mut self, sys: &HydroSystem<'_, D>) {
        let n = sys.particles.len();
        self.lag.resize(n, Tensor::<D>::zeros());
        sys.ghosts.copy_tensor(sys.n_real, &mut self.lag);
        self.balsara.resize(n, 1.0);
        sys.ghosts.copy_scalar(sys.n_real, &mut self.balsara);
    }

    /// The buffer part of [`Lagged::promote`].
    fn swap_in(&mut self, n_real: usize) {
        let promote = self.next.len() == n_real;
        let mut rotated = false;
        match self.undo {
            Undo::Armed if promote => {
                // (lag, next, spare) → (next, spare, lag): the retired lag and Balsara
                // factors stay in the spares, where `undo` finds them.
                std::mem::swap(&mut self.spare, &mut self.lag);
                std::mem::swap(&mut self.lag, &mut self.next);
                std::mem::swap(&mut self.balsara_spare, &mut self.balsara);
                self.undo = Undo::Rotated { n_next: n_real };
                rotated = true;
            }
            Undo::Armed => {
                let mut copy = std::mem::take(&mut self.copy);
                self.save_into(&mut copy);
                self.copy = copy;
                self.undo = Undo::Copied;
            }
            Undo::ArmedNext if promote => {
                // Swapped below; the undo swaps back.
                self.undo = Undo::SwappedNext { n_next: n_real }
            }
            Undo::ArmedNext if self.next.is_empty() => self.undo = Undo::FilledNext,
            Undo::ArmedNext => {
                // A `next` of another length than the real particles (not seen from the
                // integrators): keep a copy, as a full-scope step does.
                let mut copy = std::mem::take(&mut self.copy);
                self.save_into(&mut copy);
                self.copy = copy;
                self.undo = Undo::Copied;
            }
            Undo::Rotated { .. } | Undo::Copied | Undo::SwappedNext { .. } | Undo::FilledNext => {
                self.undo = Undo::Lost
            }
            Undo::Off | Undo::Lost => {}
        }
        if promote && !rotated {
            std::mem::swap(&mut self.lag, &mut self.next);
        }
    }

    /// Undo everything since [`Lagged::begin_step`]; `who` names the formulation in the
    /// error of a step that made two evaluations.
    pub(crate) fn undo(&mut self, who: &'static str) -> Result<Undone, HydroError> {
        match std::mem::replace(&mut self.undo, Undo::Off) {
            Undo::Off => Ok(Undone::RestoreSaved),
            // Nothing evaluated: the fields are as they were (the state updates only resized
            // them and mirrored real entries onto the ghosts).
            Undo::Armed => Ok(Undone::Done),
            Undo::Rotated { n_next } => {
                // (next, spare, lag) → (lag, next, spare); the promoted copy loses the ghost
                // entries the evaluation appended (its real entries were only read).
                std::mem::swap(&mut self.next, &mut self.lag);
                self.next.truncate(n_next);
                std::mem::swap(&mut self.lag, &mut self.spare);
                std::mem::swap(&mut self.balsara, &mut self.balsara_spare);
                Ok(Undone::Done)
            }
            // Nothing reads `lag` or the Balsara factors before the next evaluation, which
            // promotes `next` and recomputes them: `next` is put back, and the two are
            // emptied so that nothing (a checkpoint) sees the undone evaluation's partial
            // results (`fit` sizes them again).
            Undo::ArmedNext => Ok(Undone::Done),
            Undo::SwappedNext { n_next } => {
                std::mem::swap(&mut self.next, &mut self.lag);
                self.next.truncate(n_next);
                self.lag.clear();
                self.balsara.clear();
                Ok(Undone::Done)
            }
            Undo::FilledNext => {
                self.next.clear();
                Ok(Undone::Done)
            }
            Undo::Copied => {
                let copy = std::mem::take(&mut self.copy);
                let r = self.restore_from(&copy);
                self.copy = copy;
                r.map(|()| Undone::Done)
            }
            Undo::Lost => Err(HydroError::Undo { reason: who }),
        }
    }

    /// The fields as [n_lag, n_next, n_balsara, lag tensors..., next tensors..., balsara...]
    /// (tensors column-major) into `out` (cleared first).
    pub(crate) fn save_into(&self, out: &mut Vec<f64>) {
        out.clear();
        out.reserve_exact(3 + (self.lag.len() + self.next.len()) * D * D + self.balsara.len());
        out.extend_from_slice(&[
            self.lag.len() as f64,
            self.next.len() as f64,
            self.balsara.len() as f64,
        ]);
        for t in self.lag.iter().chain(&self.next) {
            out.extend_from_slice(t.as_slice());
        }
        out.extend_from_slice(&self.balsara);
    }

    /// The fields from [`Lagged::save_into`]'s layout (empty data: empty fields); no step in
    /// progress afterwards.
    pub(crate) fn restore_from(&mut self, data: &[f64]) -> Result<(), HydroError> {
        self.clear();
        if data.is_empty() {
            return Ok(());
        }
        let bad = || HydroError::bad_state(data.len());
        if data.len() < 3 {
            return Err(bad());
        }
        let (n_lag, n_next, n_bal) = (data[0] as usize, data[1] as usize, data[2] as usize);
        let dd = D * D;
        if data.len() != 3 + (n_lag + n_next) * dd + n_bal {
            return Err(bad());
        }
        let (tensors, bal) = data[3..].split_at((n_lag + n_next) * dd);
        let mut chunks = tensors.chunks_exact(dd).map(Tensor::<D>::from_column_slice);
        self.lag.extend(chunks.by_ref().take(n_lag));
        self.next.extend(chunks);
        self.balsara.extend_from_slice(bal);
        Ok(())
    }
}

//! Conservation diagnostics: total mass, linear and angular momentum, kinetic and internal
//! energy, with sums that are bitwise independent of the thread count.

use crate::error::AnalysisError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::{Dim, Dimension, Particles, SUM_CHUNK, Vector};

/// Neumaier-compensated sum of one slice, in index order.
fn neumaier(values: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for v in values {
        let t = s + v;
        // Neumaier's variant: the rounding error of the addition is recovered from whichever
        // operand is larger in magnitude, so it also works when |v| > |s|.
        if s.abs() >= v.abs() {
            c += (s - t) + v;
        } else {
            c += (v - t) + s;
        }
        s = t;
    }
    s + c
}

/// Deterministic, compensated sum: `values` is cut into fixed chunks of
/// [`sph_core::SUM_CHUNK`] entries, each chunk is Neumaier-summed (chunks in parallel with
/// rayon), and the chunk sums are Neumaier-summed in chunk order. The chunking does not
/// depend on the thread count, so the result is bitwise identical for any number of
/// threads (rust-ecosystem §10).
pub fn ordered_sum(values: &[f64]) -> f64 {
    let partial: Vec<f64> = values
        .par_chunks(SUM_CHUNK)
        .map(|c| neumaier(c.iter().copied()))
        .collect();
    neumaier(partial.into_iter())
}

/// Angular momentum Σ mᵢ xᵢ × vᵢ about the origin; its form depends on the dimension.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum AngularMomentum {
    /// 1-D: there is no angular momentum.
    None,
    /// 2-D: the out-of-plane component L_z = Σ m (x v_y − y v_x).
    Scalar(f64),
    /// 3-D: the vector Σ m x × v.
    Vector([f64; 3]),
}

impl AngularMomentum {
    /// Euclidean magnitude of the difference `self − other` (0 in 1-D).
    fn distance(&self, other: &Self) -> f64 {
        match (self, other) {
            (Self::Scalar(a), Self::Scalar(b)) => (a - b).abs(),
            (Self::Vector(a), Self::Vector(b)) => {
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            }
            _ => 0.0,
        }
    }
}

/// Totals of the conserved quantities of one particle state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConservationReport<const D: usize> {
    /// Number of particles.
    pub count: usize,
    /// Total mass Σ m.
    pub mass: f64,
    /// Linear momentum Σ m v.
    pub momentum: Vector<D>,
    /// Kinetic energy Σ ½ m |v|².
    pub kinetic_energy: f64,
    /// Internal energy Σ m u.
    pub internal_energy: f64,
    /// Total energy, kinetic + internal.
    pub total_energy: f64,
    /// Angular momentum about the origin.
    pub angular_momentum: AngularMomentum,
    /// Σ m |v|, the scale of the momentum drift (validation.md §10.1).
    pub momentum_scale: f64,
    /// Σ m |x| |v|, the scale of the angular-momentum drift.
    pub angular_momentum_scale: f64,
}

/// Drift of a [`ConservationReport`] against an initial one.
///
/// Each entry is `|Q − Q₀| / scale₀` with the scale taken from the *initial* report:
/// mass M₀, total energy |E₀|, momentum Σ m|v| and angular momentum Σ m|x||v|. If a scale
/// is exactly zero the absolute difference is reported instead (so a state at rest that
/// starts moving shows its momentum, not infinity).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConservationDrift {
    /// Relative mass drift.
    pub mass: f64,
    /// Relative linear-momentum drift |P − P₀| / (Σ m|v|)₀.
    pub momentum: f64,
    /// Relative total-energy drift |E − E₀| / |E₀|.
    pub energy: f64,
    /// Relative angular-momentum drift (0 in 1-D).
    pub angular_momentum: f64,
}

fn relative(diff: f64, scale: f64) -> f64 {
    if scale > 0.0 { diff / scale } else { diff }
}

impl<const D: usize> ConservationReport<D>
where
    Dim<D>: Dimension<D>,
{
    /// Totals of a particle set.
    pub fn from_particles(p: &Particles<D>) -> Self {
        // `Particles` keeps its field lengths equal, so no check is needed.
        Self::compute(p.pos(), p.vel(), p.mass(), p.u())
    }

    /// Totals from raw fields; all slices must have the length of `pos`.
    pub fn from_fields(
        pos: &[Vector<D>],
        vel: &[Vector<D>],
        mass: &[f64],
        u: &[f64],
    ) -> Result<Self, AnalysisError> {
        let n = pos.len();
        for (name, len) in [("vel", vel.len()), ("mass", mass.len()), ("u", u.len())] {
            if len != n {
                return Err(AnalysisError::LengthMismatch {
                    name,
                    expected: n,
                    found: len,
                });
            }
        }
        Ok(Self::compute(pos, vel, mass, u))
    }

    /// Totals of fields of equal length.
    fn compute(pos: &[Vector<D>], vel: &[Vector<D>], mass: &[f64], u: &[f64]) -> Self {
        let n = pos.len();
        let per = |f: &(dyn Fn(usize) -> f64 + Sync)| -> f64 {
            let terms: Vec<f64> = (0..n).into_par_iter().map(f).collect();
            ordered_sum(&terms)
        };
        let mut momentum = Vector::<D>::zeros();
        for k in 0..D {
            momentum[k] = per(&|i| mass[i] * vel[i][k]);
        }
        let kinetic_energy = per(&|i| 0.5 * mass[i] * vel[i].norm_squared());
        let internal_energy = per(&|i| mass[i] * u[i]);
        // x × v in 2-D (z component) and 3-D; x and v are indexed by component so that the
        // code stays generic over D.
        let cross = |i: usize, c: usize| -> f64 {
            let (x, v) = (&pos[i], &vel[i]);
            let (a, b) = ((c + 1) % 3, (c + 2) % 3);
            x[a] * v[b] - x[b] * v[a]
        };
        let angular_momentum = match D {
            2 => AngularMomentum::Scalar(per(&|i| {
                mass[i] * (pos[i][0] * vel[i][1] - pos[i][1] * vel[i][0])
            })),
            3 => AngularMomentum::Vector([
                per(&|i| mass[i] * cross(i, 0)),
                per(&|i| mass[i] * cross(i, 1)),
                per(&|i| mass[i] * cross(i, 2)),
            ]),
            _ => AngularMomentum::None,
        };
        Self {
            count: n,
            mass: per(&|i| mass[i]),
            momentum,
            kinetic_energy,
            internal_energy,
            total_energy: kinetic_energy + internal_energy,
            angular_momentum,
            momentum_scale: per(&|i| mass[i] * vel[i].norm()),
            angular_momentum_scale: per(&|i| mass[i] * pos[i].norm() * vel[i].norm()),
        }
    }

    /// Drift of `self` relative to `initial` (see [`ConservationDrift`]).
    pub fn drift(&self, initial: &Self) -> ConservationDrift {
        ConservationDrift {
            mass: relative((self.mass - initial.mass).abs(), initial.mass.abs()),
            momentum: relative(
                (self.momentum - initial.momentum).norm(),
                initial.momentum_scale,
            ),
            energy: relative(
                (self.total_energy - initial.total_energy).abs(),
                initial.total_energy.abs(),
            ),
            angular_momentum: relative(
                self.angular_momentum.distance(&initial.angular_momentum),
                initial.angular_momentum_scale,
            ),
        }
    }
}

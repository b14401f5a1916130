//! Pieces shared by PSPH and FSISPH beside the pair engine: summation densities, the
//! linearly corrected velocity gradient, the ideal-h moment, the time-step diagnostics and the
//! lagged-field bookkeeping (the same conventions as classic SPH, spec §3.1, §5.3).

use crate::engine::{Pair, PairGeometry, pair_sums};
use crate::error::HydroError;
use crate::formulation::{Derivatives, HydroSystem};
use crate::material::DensityUpdate;
use crate::smoothing::IdealH;
use rayon::prelude::*;
use sph_core::{Dim, Dimension, Tensor, Vector};
use sph_kernels::Kernel;

/// Per-particle accumulator of the kinematic sums of a force loop.
#[derive(Clone, Copy, Debug)]
pub(crate) struct KinAcc<const D: usize> {
    /// −Σ w_j (δv_ij ⊗ ∇W_i).
    pub a: Tensor<D>,
    /// −Σ w_j (r_ij ⊗ ∇W_i).
    pub m: Tensor<D>,
    pub n_nb: usize,
    pub moment: f64,
    pub max_q: f64,
    /// max |v_ij|² (the square root is taken once, in [`finish_kinematics`]).
    pub max_vij2: f64,
}

impl<const D: usize> Default for KinAcc<D> {
    fn default() -> Self {
        Self {
            a: Tensor::<D>::zeros(),
            m: Tensor::<D>::zeros(),
            n_nb: 0,
            moment: 0.0,
            max_q: 0.0,
            max_vij2: 0.0,
        }
    }
}

impl<const D: usize> KinAcc<D> {
    /// M −= w r_ij ⊗ ∇W_i, the matrix of the linear correction of the velocity gradient (a
    /// pass that has it from an earlier pass over the same pairs in the same order, with the
    /// same weights, skips it: FSISPH's linear gradient correction, whose M̃ is this M).
    #[inline(always)]
    pub fn add_m(&mut self, p: &Pair<D>, w: f64) {
        self.m -= (p.r_ij * p.grad_i.transpose()) * w;
    }

    /// A −= w δv ⊗ ∇W_i (the velocity gradient's numerator; M is [`Self::add_m`]), plus the
    /// ideal-h moment and the time-step diagnostics. `vol_ratio` overrides the volume ratio
    /// V_j/V_i = m_jρ_i/(m_iρ_j) that weights other-material neighbours in the moment; `vij2` is
    /// |v_ij|² (for the time-step diagnostic).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn add_weighted(
        &mut self,
        sys: &HydroSystem<'_, D>,
        i: usize,
        p: &Pair<D>,
        w: f64,
        dv: &Vector<D>,
        q_i: f64,
        vij2: f64,
        vol_ratio: Option<f64>,
    ) {
        let part = sys.particles;
        let (mass, rho, mat) = (part.mass(), part.rho(), part.material());
        let j = p.j;
        self.a -= (dv * p.grad_i.transpose()) * w;
        if p.w_i > 0.0 {
            self.n_nb += 1;
        }
        // Ideal-h moment: f_ij = 1 within a material, the volume ratio across (spec §5.3).
        let f = if mat[i] == mat[j] {
            1.0
        } else {
            vol_ratio.unwrap_or_else(|| mass[j] * rho[i] / (mass[i] * rho[j]))
        };
        self.moment += f * p.dwdq_i.abs();
        self.max_q = self.max_q.max(q_i);
        self.max_vij2 = self.max_vij2.max(vij2);
    }
}

/// Fill `grad_v` (the formulation's copy, indexed like the real particles: A M⁻¹ when M is
/// well conditioned and there are more than 2^D neighbours, else A·`fallback(i)`), and in
/// `out` div_v = tr(∇v), drhodt = −ρ tr(∇v), h_ideal, max_q, max_vij and dxdt = v.
/// `accs` holds the per-particle accumulators of the real particles `lo..lo + accs.len()`
/// (a chunk or all of them) and `kin` picks the [`KinAcc`] out of one, so a formulation's
/// larger accumulator needs no copy of its kinematic part (at 1e6 particles in 3-D that copy
/// was 176 MB).
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish_kinematics<const D: usize, A: Sync>(
    sys: &HydroSystem<'_, D>,
    ideal: &IdealH,
    lo: usize,
    accs: &[A],
    kin: impl Fn(&A) -> &KinAcc<D> + Sync,
    fallback: impl Fn(usize) -> f64 + Sync,
    grad_v: &mut [Tensor<D>],
    out: &mut Derivatives<D>,
) where
    Dim<D>: Dimension<D>,
{
    let part = sys.particles;
    let (rho, h, vel) = (part.rho(), part.h(), part.vel());
    let two_d = 1usize << D;
    let range = lo..lo + accs.len();
    grad_v[range.clone()]
        .par_iter_mut()
        .zip(out.drhodt[range.clone()].par_iter_mut())
        .zip(out.div_v[range.clone()].par_iter_mut())
        .zip(accs)
        .enumerate()
        .for_each(|(k, (((g, dr), dv), a))| {
            let i = lo + k;
            let a = kin(a);
            let corrected = if a.n_nb > two_d && Dim::<D>::determinant(&a.m).abs() > 1e-10 {
                Dim::<D>::inverse(&a.m).map(|minv| a.a * minv)
            } else {
                None
            };
            *g = corrected.unwrap_or(a.a * fallback(i));
            *dv = g.trace();
            *dr = -rho[i] * *dv;
        });
    out.h_ideal[range.clone()]
        .par_iter_mut()
        .zip(accs)
        .enumerate()
        .for_each(|(k, (hn, a))| {
            let i = lo + k;
            let m = kin(a).moment;
            let z = match D {
                1 => m,
                2 => m.sqrt(),
                _ => m.cbrt(),
            };
            *hn = ideal.relax(h[i], z);
        });
    for (i, a) in range.zip(accs.iter().map(&kin)) {
        out.max_q[i] = a.max_q;
        // sqrt is monotonic and correctly rounded: sqrt(max) = max(sqrt), bitwise.
        out.max_vij[i] = a.max_vij2.sqrt();
        out.dxdt[i] = vel[i];
    }
}

/// Summation density for the real particles of materials with [`DensityUpdate::Summation`]:
/// ρ_i = m_i W(0, h_i) + Σ_j m̂_j W(r_ij, h), with h = h_i (gather, `scatter = false`) or
/// h = h_j (scatter, the reference code's SPH and PSPH form, spec §3.1–3.2). With `fsi` the
/// neighbours of another material count with i's own mass, m̂_j = m_i (the reference code's
/// FSISumMassDensity, spec §1.8, always a gather: no smearing of the density across a
/// contact); otherwise m̂_j = m_j (textbook SPH).
pub(crate) fn summation_density<const D: usize, K: Kernel<D>>(
    sys: &HydroSystem<'_, D>,
    geo: &PairGeometry<'_, D, K>,
    fsi: bool,
    scatter: bool,
    chunk: usize,
    rho: &mut [f64],
) {
    let part = sys.particles;
    let (mass, mat) = (part.mass(), part.material());
    let summation: Vec<bool> = sys
        .materials
        .iter()
        .map(|(_, _, m)| m.density == DensityUpdate::Summation)
        .collect();
    // m̂ W of one side, seen from `me` (`p` seen from `me`): the neighbour's mass, or the
    // particle's own across materials with `fsi` (spec §3.1); W with h_j (scatter) or h_i.
    let side = |me: usize, p: &Pair<D>| {
        let m = if fsi && mat[p.j] != mat[me] {
            mass[me]
        } else {
            mass[p.j]
        };
        m * if scatter { p.w_j } else { p.w_i }
    };
    // A symmetric pass: a pair inside a chunk is visited once and gives both sides (both
    // kernel values are computed for every visit anyway).
    let sums = pair_sums(geo, chunk, (part.len(), sys.n_real), 0.0, |acc, me, p| {
        *acc += side(me, p)
    });
    rho[..sys.n_real]
        .par_iter_mut()
        .zip(sums)
        .enumerate()
        .for_each(|(i, (r, sum))| {
            if summation[mat[i].index()] {
                *r = mass[i] * geo.self_weight(i) + sum;
            }
        });
}

/// Promote the last evaluation's tensor field to the copy the next evaluation reads (the
/// lag of spec §2.2) and mirror it onto the ghosts.
pub(crate) fn lag_promote<const D: usize>(
    sys: &HydroSystem<'_, D>,
    lag: &mut Vec<Tensor<D>>,
    next: &mut Vec<Tensor<D>>,
) {
    if next.len() == sys.n_real {
        std::mem::swap(lag, next);
        // A second state update without an evaluation in between (RK2's predictor) must
        // keep this copy, not swap back to the older one.
        next.clear();
    }
    lag.resize(sys.particles.len(), Tensor::<D>::zeros());
    sys.ghosts.copy_tensor(sys.n_real, lag);
}

/// Flatten tensor fields: [count, len_0, .., len_{k-1}, entries...] (column-major).
/// Appended to `out`, whose storage is reused (`Formulation::save_state_into`).
pub(crate) fn save_tensors<const D: usize>(out: &mut Vec<f64>, fields: &[&Vec<Tensor<D>>]) {
    out.push(fields.len() as f64);
    out.extend(fields.iter().map(|f| f.len() as f64));
    out.reserve(fields.iter().map(|f| f.len() * D * D).sum());
    for f in fields {
        for t in f.iter() {
            out.extend_from_slice(t.as_slice());
        }
    }
}

/// Inverse of [`save_tensors`]; an empty slice gives `k` empty fields.
pub(crate) fn restore_tensors<const D: usize>(
    data: &[f64],
    k: usize,
) -> Result<Vec<Vec<Tensor<D>>>, HydroError> {
    if data.is_empty() {
        return Ok(vec![Vec::new(); k]);
    }
    let bad = || HydroError::bad_state(data.len());
    if data[0] as usize != k || data.len() < 1 + k {
        return Err(bad());
    }
    let lens: Vec<usize> = data[1..1 + k].iter().map(|&x| x as usize).collect();
    let dd = D * D;
    if data.len() != 1 + k + lens.iter().sum::<usize>() * dd {
        return Err(bad());
    }
    let mut chunks = data[1 + k..]
        .chunks_exact(dd)
        .map(Tensor::<D>::from_column_slice);
    Ok(lens
        .iter()
        .map(|&n| chunks.by_ref().take(n).collect())
        .collect())
}

/// Error for the first non-finite du/dt or dv/dt.
pub(crate) fn check_derivatives<const D: usize>(
    sys: &HydroSystem<'_, D>,
    out: &Derivatives<D>,
) -> Result<(), HydroError> {
    let part = sys.particles;
    crate::material::check_finite(part, sys.materials, "du/dt", &out.dudt)?;
    crate::material::check_finite(part, sys.materials, "drho/dt", &out.drhodt)?;
    if let Some(i) = out
        .dvdt
        .iter()
        .position(|a| !a.iter().all(|x| x.is_finite()))
    {
        return Err(HydroError::NonFinite {
            field: "dv/dt",
            index: i,
            id: part.id()[i],
            material: sys
                .materials
                .name(part.material()[i])
                .unwrap_or("?")
                .to_string(),
            value: out.dvdt[i]
                .iter()
                .copied()
                .find(|x| !x.is_finite())
                .unwrap_or(f64::NAN),
        });
    }
    Ok(())
}

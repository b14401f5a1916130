//! FSISPH (Pearl, Raskin & Owen; paper §III, spec §1): a density–energy SPH for materials of
//! very different density and compressibility, with an interface velocity in continuity and
//! energy, slip/no-slip interface conditions, conservative diffusion, interface normals, a
//! viscosity reduced across slip interfaces and deviatoric stress for solids.
//!
//! Per pair (i, j), seen from i, with ∇W_i, ∇W_j both gradients w.r.t. r_i (spec §0):
//!
//! * acceleration (eq. 8–9): a_i = σ_i ∇W_i/(ρ_iρ_j) − ½Π∇W_i, a_j likewise with ∇W_j,
//!   v̇_i = Σ_j m_j (a_i + a_j) (the sign of eq. 9 corrected for the convention, §1.12 item 3);
//! * continuity (eq. 11, sign corrected): ρ̇_i = 2ρ_i Σ_j V_j (v_i − v*_i)·∇W_i;
//! * consistent work (eq. 12, sign corrected): e_i = −2 a_i·(v_i − v*_i), u̇⁰_i = Σ_j m_j e_i;
//! * compatible energy: f_ij (eq. 13) or the defect split (spec §1.7) of v_ij^½·A_ij,
//!   A_ij = −(a_i + a_j), which conserves Σ m(½v² + u) to round-off.
//!
//! Options are in [`FsisphConfig`]; the presets are [`FsisphConfig::paper`] and
//! [`FsisphConfig::hllc`].

mod config;
pub mod interface;
pub(crate) mod kinematics;

pub use config::{
    DensityDiffusion, EnergyPartition, FsisphConfig, InterfaceConditions, InterfaceStress,
    PairCondition, ViscosityReduction,
};

use crate::engine::{Pair, PairCache, PairGeometry, pair_sums};
use crate::error::HydroError;
use crate::formulation::{Derivatives, DtVote, Formulation, HydroSystem, Thermo, UndoScope};
use crate::material::evaluate_eos;
use crate::smoothing::IdealH;
use crate::sph::dt_vote_all;
use crate::viscosity::{ArtificialViscosity, ViscosityPair, balsara_factors};
use interface::{
    ConditionKind, InterfaceCondition, InterfaceMethod, InterfacePair, InterfaceState, NoSlip,
    SideStress,
};
use kinematics::{KinAcc, finish_kinematics, lag_promote, summation_density};
use rayon::prelude::*;
use sph_core::{Dim, Dimension, SymTensor, Tensor, Vector};
use sph_kernels::Kernel;
use sph_strength::{StrengthState, jaumann_rate};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// Machine ε, the reference code's "tiny".
const TINY: f64 = f64::EPSILON;
/// ε² of the diffusion denominators r² + ε² h̄² (the viscosity's 1e-2, spec §2.1).
const DIFF_EPS2: f64 = 1e-2;
/// The f_ij partition (eq. 13) is used only where its denominator e_i + e_j is at least this
/// fraction of |e_i| + |e_j|: below it f_ij amplifies round-off (and diverges where the
/// consistent works cancel), and the pair falls back to the defect split.
const FIJ_GUARD: f64 = 1e-2;

/// The FSISPH formulation over kernel `K` and viscosity `Q`.
#[derive(Debug)]
pub struct Fsisph<const D: usize, K, Q> {
    kernel: K,
    viscosity: Q,
    /// What the time-step vote needs (n_perh, the viscosity's stiffness).
    limits: crate::sph::StepLimits,
    config: FsisphConfig,
    ideal_h: IdealH,
    n_mat: usize,
    /// Condition of each material pair (row-major n_mat × n_mat, symmetric).
    conditions: Vec<ConditionKind>,
    solid: Vec<bool>,
    /// P-wave modulus K + 4μ/3 and shear modulus μ (real and ghost particles).
    modulus: Vec<f64>,
    shear: Vec<f64>,
    balsara: Vec<f64>,
    grad_v_lag: Vec<Tensor<D>>,
    grad_v_next: Vec<Tensor<D>>,
    normal_lag: Vec<Vector<D>>,
    normal_next: Vec<Vector<D>>,
    smooth_lag: Vec<f64>,
    smooth_next: Vec<f64>,
    grad_p_lag: Vec<Vector<D>>,
    grad_p_next: Vec<Vector<D>>,
    /// Half-step velocities of the last evaluation (paper eq. 10), real and ghost.
    v_loop: Vec<Vector<D>>,
    multi: bool,
    strength: bool,
    dt_hint: AtomicU64,
    interface_pairs: AtomicUsize,
    /// The evaluation's per-pair compatible-energy pieces ([`FsisphConfig::pair_cache`]).
    cache: PairCache,
    /// 1/h per particle for the evaluation's pair loops (scratch, not state).
    inv_h: Vec<f64>,
    /// V = m/ρ of every particle for the current evaluation (one division per particle
    /// instead of one per pair side in the correction and force passes; the same bits).
    vol: Vec<f64>,
    /// C_i = M̃_i⁻ᵀ of the linear gradient correction ([`FsisphConfig::linear_correction`],
    /// spec §1.4), real and ghost, from the last evaluation's positions and volumes; empty
    /// when the correction is off. Recomputed at the start of every evaluation, but kept in
    /// the checkpoint because a compatible pass after a restart may recompute its pairs
    /// before the next evaluation.
    corr: Vec<Tensor<D>>,
    /// What an RK2 step's undo puts back ([`UndoScope::NextEvaluation`]); leapfrog steps
    /// use the integrator's copy instead.
    step_undo: StepUndo,
}

/// The undo record of a [`UndoScope::NextEvaluation`] step. Its evaluation promotes each
/// lagged field's last value (`*_next`) by a swap with the copy it retires (`*_lag`); the undo
/// swaps the promoted values back into `*_next` and empties the lags, which the next
/// evaluation's promotion refills before anything reads them. Fields with nothing to promote
/// (an empty `*_next`) are emptied again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
enum StepUndo {
    /// No such step in progress: an undo restores the integrator's copy.
    #[default]
    Off,
    /// A step began and nothing has been evaluated yet.
    Armed,
    /// The step's evaluation promoted the fields marked (∇v, normals, ∇P, smoothing) of
    /// `n_real` particles.
    Promoted { n_real: usize, fields: [bool; 4] },
    /// A second evaluation, or a last value of another length than the real particles:
    /// the swap cannot undo it.
    Lost,
}

/// FSISPH's strength code is compiled in (cargo feature `strength`, default).
pub const STRENGTH_CODE: bool = cfg!(feature = "strength");

/// FSISPH's material-interface code is compiled in (cargo feature `interface`, default).
pub const INTERFACE_CODE: bool = cfg!(feature = "interface");

/// The mean van Leer limiter φ = ½(VL(x_i) + VL(x_j)) of a pair's pressure reconstruction,
/// x_k = a_k/b with a_k = 2 d_k (the half-separation increments) and b = Δp (spec §1.5g);
/// VL(x) = 4x/(1 + x)² (≤ 1) for x > 0, else 0. Each term is 4 a_k b/(a_k + b)² for
/// a_k b > 0, and the mean of two is 2b (a_i S_j + a_j S_i)/(S_i S_j) with S_k = (a_k + b)²:
/// one division instead of the three of the per-term form (division is the slowest
/// arithmetic of this per-pair path). Seen from j, (a_i, a_j, b) becomes (−a_j, −a_i, −b), and
/// every product and sum below then has the same bits, so φ is bitwise symmetric. For
/// |b| ≥ TINY, |a_k + b| ≥ |b| where a_k b > 0, so S_i S_j cannot underflow; an overflowing
/// product (pressures beyond ~1e75) takes the per-term form.
#[inline(always)]
fn van_leer_pair(ai: f64, aj: f64, b: f64) -> f64 {
    let (pi, pj) = (ai * b > 0.0, aj * b > 0.0);
    let (si, sj) = ((ai + b) * (ai + b), (aj + b) * (aj + b));
    match (pi, pj) {
        (false, false) => 0.0,
        (true, false) => 2.0 * ai * b / si,
        (false, true) => 2.0 * aj * b / sj,
        (true, true) => {
            let den = si * sj;
            if den.is_finite() {
                2.0 * b * (ai * sj + aj * si) / den
            } else {
                2.0 * ai * b / si + 2.0 * aj * b / sj
            }
        }
    }
    .min(1.0)
}

/// A pair's accelerations, interface velocities, diffusion and consistent work of i.
struct PairCore<const D: usize> {
    pa: PairAccel<D>,
    vsi: Vector<D>,
    vsj: Vector<D>,
    d: f64,
    e_i: f64,
    /// |v_i − v_j|², the same bits from either side (the time-step diagnostic).
    vij2: f64,
}

/// The acceleration pieces of one pair.
struct PairAccel<const D: usize> {
    /// The kernel gradient ∇W_i the pair's momentum, continuity and consistent work use:
    /// M̃_i⁻ᵀ∇W_i under the linear correction, else ∇W_i.
    g_i: Vector<D>,
    /// The same for j: M̃_j⁻ᵀ∇W_j or ∇W_j.
    g_j: Vector<D>,
    a_i: Vector<D>,
    a_j: Vector<D>,
    /// Viscous pressures Π ρ_i ρ_j as i and as j compute them (time-step vote).
    q_i: f64,
    q_j: f64,
    same: bool,
    cond: ConditionKind,
}

impl<const D: usize> PairCore<D> {
    /// The pair seen from j, given j's consistent work `e_j` (as [`Fsisph::e_j`] computes
    /// it): exactly the bits j's own `pair_core` gives. The gradients and accelerations
    /// change sign and swap (C·(−g) = −(C·g), the stress and viscosity are
    /// symmetric in i and j), the interface velocities swap, the diffusion is antisymmetric
    /// (spec §1.5, the property tests of the interface model).
    #[inline(always)]
    fn seen_from_j(&self, e_j: f64) -> Self {
        let pa = &self.pa;
        Self {
            pa: PairAccel {
                g_i: -pa.g_j,
                g_j: -pa.g_i,
                a_i: -pa.a_j,
                a_j: -pa.a_i,
                q_i: pa.q_j,
                q_j: pa.q_i,
                same: pa.same,
                cond: pa.cond,
            },
            vsi: self.vsj,
            vsj: self.vsi,
            d: -self.d,
            e_i: e_j,
            vij2: self.vij2,
        }
    }
}

#[derive(Clone, Copy)]
struct Acc<const D: usize> {
    dv: Vector<D>,
    du: f64,
    div: f64,
    drho_diff: f64,
    kin: KinAcc<D>,
    a_loc: Tensor<D>,
    m_loc: Tensor<D>,
    normal: Vector<D>,
    sm_num: f64,
    sm_den: f64,
    gp: Vector<D>,
    n_iface: usize,
}

/// What one side's sums of a force-loop pair read besides the pair: the particle fields and the
/// loop's switches ([`Fsisph::evaluate`]). A method rather than a closure so that both sides'
/// calls are inlined (`#[inline(always)]`; a closure this size was left out of line, and the
/// side seen from j was then built in memory), with the same expression for both sides.
struct SideSums<'a, const D: usize> {
    sys: &'a HydroSystem<'a, D>,
    thermo: &'a Thermo,
    mass: &'a [f64],
    rho: &'a [f64],
    h: &'a [f64],
    vel: &'a [Vector<D>],
    vl: &'a [Vector<D>],
    vol: &'a [f64],
    normal_lag: &'a [Vector<D>],
    cd: f64,
    have_m: bool,
    strength: bool,
    need_gp: bool,
    multi: bool,
    smooth: bool,
}

impl<const D: usize> SideSums<'_, D> {
    /// One side's sums of a pair, seen from `me` (`p` and `core` seen from `me`).
    #[inline(always)]
    fn add(&self, acc: &mut Acc<D>, me: usize, p: &Pair<D>, core: &PairCore<D>) {
        let (sys, thermo, cd, have_m) = (self.sys, self.thermo, self.cd, self.have_m);
        let (mass, rho, h, vel, vl, vol) =
            (self.mass, self.rho, self.h, self.vel, self.vl, self.vol);
        let (strength, need_gp, multi, smooth) =
            (self.strength, self.need_gp, self.multi, self.smooth);
        let ot = p.j;
        let pa = &core.pa;
        acc.dv += (pa.a_i + pa.a_j) * mass[ot];
        let dv_me = vl[me] - core.vsi;
        // Consistent work (eq. 12, sign corrected) plus energy diffusion (eq. 23).
        acc.du += mass[ot] * (core.e_i + core.d);
        let vol_ot = vol[ot];
        acc.div += vol_ot * dv_me.dot(&pa.g_i);
        if pa.same && cd > 0.0 {
            // Paper eq. 22.
            let hb = 0.5 * (h[me] + h[ot]);
            let cb = 0.5 * (thermo.sound_speed[me] + thermo.sound_speed[ot]);
            let gbar = (p.grad_i + p.grad_j) * 0.5;
            acc.drho_diff -= cd * mass[ot] * (rho[ot] - rho[me]) * cb * hb * p.r_ij.dot(&gbar)
                / (rho[ot] * (p.r * p.r + DIFF_EPS2 * hb * hb));
        }
        if !have_m {
            acc.kin.add_m(p, vol_ot);
        }
        acc.kin
            .add_weighted(sys, me, p, vol_ot, &(dv_me * 2.0), pa.q_i, core.vij2, None);
        if strength && pa.same {
            let v_ij = vel[me] - vel[ot];
            acc.a_loc -= (v_ij * p.grad_i.transpose()) * vol_ot;
            acc.m_loc -= (p.r_ij * p.grad_i.transpose()) * vol_ot;
        }
        if need_gp {
            acc.gp -= p.grad_i * (vol_ot * (thermo.pressure[me] - thermo.pressure[ot]));
        }
        if multi {
            if !pa.same {
                // Eq. 24 with the corrected sign: ∇W points towards the
                // neighbour, so the sum over the other material points out of
                // this particle's material.
                acc.normal += p.grad_i * vol_ot;
                acc.n_iface += 1;
            }
            if smooth {
                let (ni, nj) = (self.normal_lag[me], self.normal_lag[ot]);
                if ni != Vector::<D>::zeros() && nj != Vector::<D>::zeros() {
                    let s = if pa.same { 1.0 } else { -1.0 };
                    let w = vol_ot * 0.5 * (p.w_i + p.w_j);
                    acc.sm_num += w * (s * ni.dot(&nj)).max(0.0);
                    acc.sm_den += w;
                }
            }
        }
    }
}

impl<const D: usize> Default for Acc<D> {
    fn default() -> Self {
        Self {
            dv: Vector::<D>::zeros(),
            du: 0.0,
            div: 0.0,
            drho_diff: 0.0,
            kin: KinAcc::default(),
            a_loc: Tensor::<D>::zeros(),
            m_loc: Tensor::<D>::zeros(),
            normal: Vector::<D>::zeros(),
            sm_num: 0.0,
            sm_den: 0.0,
            gp: Vector::<D>::zeros(),
            n_iface: 0,
        }
    }
}

impl<const D: usize, K: Kernel<D>, Q: ArtificialViscosity<D>> Fsisph<D, K, Q>
where
    Dim<D>: Dimension<D>,
{
    /// An FSISPH formulation; the configuration is validated.
    pub fn new(kernel: K, viscosity: Q, config: FsisphConfig) -> Result<Self, HydroError> {
        config.validate()?;
        let ideal_h = IdealH::new::<K, D>(&kernel, config.smoothing);
        let limits = crate::sph::StepLimits::new(&kernel, &viscosity, config.smoothing.n_per_h);
        Ok(Self {
            kernel,
            viscosity,
            limits,
            config,
            ideal_h,
            n_mat: 0,
            conditions: Vec::new(),
            solid: Vec::new(),
            modulus: Vec::new(),
            shear: Vec::new(),
            balsara: Vec::new(),
            grad_v_lag: Vec::new(),
            grad_v_next: Vec::new(),
            normal_lag: Vec::new(),
            normal_next: Vec::new(),
            smooth_lag: Vec::new(),
            smooth_next: Vec::new(),
            grad_p_lag: Vec::new(),
            grad_p_next: Vec::new(),
            v_loop: Vec::new(),
            step_undo: StepUndo::Off,
            multi: false,
            strength: false,
            dt_hint: AtomicU64::new(0f64.to_bits()),
            interface_pairs: AtomicUsize::new(0),
            cache: PairCache::default(),
            inv_h: Vec::new(),
            vol: Vec::new(),
            corr: Vec::new(),
        })
    }

    /// The options.
    pub fn config(&self) -> &FsisphConfig {
        &self.config
    }

    /// Unit interface normals of the last evaluation (eq. 24, outward; zero away from
    /// interfaces). They are used by the next evaluation.
    pub fn normals(&self) -> &[Vector<D>] {
        if self.normal_next.is_empty() {
            &self.normal_lag
        } else {
            &self.normal_next
        }
    }

    /// True if the last `update_aux` saw more than one material (otherwise all interface work
    /// is skipped).
    pub fn is_multi_material(&self) -> bool {
        self.multi
    }

    /// Number of different-material pair visits in the last evaluation (0 for one material).
    pub fn interface_pair_count(&self) -> usize {
        self.interface_pairs.load(Ordering::Relaxed)
    }

    /// Set the Δt used by the half-step velocity of eq. 10 for the next evaluation (by
    /// default the last time-step vote of this formulation).
    pub fn set_step_hint(&self, dt: f64) {
        self.dt_hint.store(dt.to_bits(), Ordering::Relaxed);
    }

    /// Heap bytes of the pair cache ([`FsisphConfig::pair_cache`]) and the number of
    /// compatible-pass blocks so far that recomputed their pairs instead of reading it.
    pub fn pair_cache_stats(&self) -> (usize, usize) {
        (self.cache.bytes(), self.cache.recomputed_blocks())
    }

    fn need_grad_p(&self) -> bool {
        matches!(self.config.interface_state, InterfaceMethod::Hllc)
            || matches!(
                self.config.density_diffusion,
                config::DensityDiffusion::VelocityInterface { coefficient } if coefficient > 0.0
            )
    }

    /// Resolve the per-pair condition table against the scene's materials.
    fn resolve(&mut self, sys: &HydroSystem<'_, D>) -> Result<(), HydroError> {
        let n = sys.materials.len();
        self.n_mat = n;
        self.conditions = vec![self.config.conditions.default; n * n];
        for pc in &self.config.conditions.pairs {
            let id = |name: &String| {
                sys.materials
                    .by_name(name)
                    .ok_or_else(|| HydroError::UnsupportedMaterial {
                        formulation: "fsisph",
                        material: name.clone(),
                        reason: "named in `conditions.pairs` but not a material of the scene"
                            .into(),
                    })
            };
            let a = id(&pc.materials[0])?.index();
            let b = id(&pc.materials[1])?.index();
            self.conditions[a * n + b] = pc.condition;
            self.conditions[b * n + a] = pc.condition;
        }
        self.solid = sys.materials.iter().map(|(_, _, m)| m.is_solid()).collect();
        if !STRENGTH_CODE
            && let Some((_, name, _)) = sys.materials.iter().find(|(_, _, m)| m.is_solid())
        {
            return Err(HydroError::UnsupportedMaterial {
                formulation: "fsisph",
                material: name.to_string(),
                reason: "it is solid, and this build has no strength code (cargo feature \
                         `strength` is off)"
                    .into(),
            });
        }
        Ok(())
    }

    /// Strength work is on: the build has it (a constant, so without the feature the
    /// branches it guards are compiled out) and the scene has a solid with stress fields.
    #[inline(always)]
    fn strength_on(&self) -> bool {
        STRENGTH_CODE && self.strength
    }

    /// Interface work is on: the build has it (constant) and the particles span more than
    /// one material.
    #[inline(always)]
    fn multi_on(&self) -> bool {
        INTERFACE_CODE && self.multi
    }

    /// The pair loops run their full instantiation (`FULL = true`: interface and strength
    /// paths) only when the scene needs one of them; one fluid material gets the lean one,
    /// so it executes what a build without those features executes (docs/performance.md,
    /// "Model only what a scene requires").
    #[inline(always)]
    fn full_physics(&self) -> bool {
        self.multi_on() || self.strength_on()
    }

    /// Pressure of i and j linearly reconstructed to the pair mid-point with the lagged
    /// pressure gradient and a van Leer limiter (spec §1.5g). Symmetric under i ↔ j.
    #[inline(always)]
    fn reconstruct(&self, pr: &[f64], i: usize, j: usize, r_ij: &Vector<D>) -> (f64, f64) {
        let (yi, yj) = (pr[i], pr[j]);
        let d0 = yi - yj;
        if d0 == 0.0 || self.grad_p_lag.len() <= i.max(j) {
            return (yi, yj);
        }
        let di = 0.5 * self.grad_p_lag[i].dot(r_ij);
        let dj = 0.5 * self.grad_p_lag[j].dot(r_ij);
        let b = if d0.abs() < TINY {
            TINY.copysign(d0)
        } else {
            d0
        };
        let phi = van_leer_pair(2.0 * di, 2.0 * dj, b);
        (yi - phi * di, yj + phi * dj)
    }

    #[inline(always)]
    fn side<const FULL: bool>(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        k: usize,
        same: bool,
    ) -> SideStress<D> {
        let part = sys.particles;
        let mk = part.material()[k].index();
        let p = if same {
            thermo.pressure[k]
        } else {
            thermo.pressure[k].max(self.config.interface_pmin)
        };
        let s = if FULL
            && self.strength_on()
            && self.solid[mk]
            && (same || !self.config.zero_interface_deviator)
        {
            part.stress().map(|s| s[k])
        } else {
            None
        };
        SideStress { p, s }
    }

    /// Viscosity reduction factor of a slip pair (eq. 27 corrected, or spec §1.9).
    #[inline(always)]
    fn reduction(&self, i: usize, j: usize, v_ij: &Vector<D>) -> f64 {
        let vn = v_ij.norm();
        if vn == 0.0 || self.normal_lag.len() <= i.max(j) {
            return 1.0;
        }
        let (ni, nj) = (self.normal_lag[i], self.normal_lag[j]);
        if ni == Vector::<D>::zeros() || nj == Vector::<D>::zeros() {
            return 1.0;
        }
        let vh = v_ij / vn;
        match self.config.viscosity_reduction {
            ViscosityReduction::Off => 1.0,
            ViscosityReduction::Normals => {
                // n_i points out of i's material (towards j), n_j out of j's: an approaching
                // pair has n_i·v̂ > 0 and n_j·v̂ < 0, a sliding pair has both ≈ 0.
                ni.dot(&vh).max(0.0) * (-(nj.dot(&vh))).max(0.0)
            }
            ViscosityReduction::Ramped => {
                let (si, sj) = (self.smooth_lag[i], self.smooth_lag[j]);
                let (smax, smin) = (si.max(sj), si.min(sj));
                let sigma = (1.0 - 10.0 * (0.97 - smax).clamp(0.0, 0.10))
                    * (1.0 - 5.0 * (0.90 - smin).clamp(0.0, 0.20));
                let nij = nj * sj - ni * si;
                let nn = nij.norm();
                let f = if nn > 0.0 {
                    (nij / nn).dot(&vh).abs()
                } else {
                    1.0
                };
                (1.0 - sigma) + sigma * f * f
            }
        }
    }

    /// Accelerations a_i, a_j of eq. 8 for one pair. `FULL = false` is the lean
    /// instantiation for one fluid material (see [`Self::full_physics`]): every pair is
    /// same-material and stress-free, so the interface and strength branches are not in it.
    #[inline(always)]
    fn accel<const FULL: bool>(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        i: usize,
        p: &Pair<D>,
    ) -> PairAccel<D> {
        let part = sys.particles;
        let (rho, vel, h, mat) = (part.rho(), part.vel(), part.h(), part.material());
        let j = p.j;
        let (mi, mj) = (mat[i].index(), mat[j].index());
        // The lean instantiation runs only when every particle has one material
        // (`full_physics`), so "same material" is then a compile-time fact.
        debug_assert!(
            FULL || mi == mj,
            "lean FSISPH pair loop on a two-material pair"
        );
        let same = !FULL || mi == mj;
        let cond = if same {
            ConditionKind::NoSlip
        } else {
            self.conditions[mi * self.n_mat + mj]
        };
        let v_ij = vel[i] - vel[j];
        // Pair-averaged viscosity inputs (paper eq. 25–26, spec §1.5d): Π_ij = Π_ji.
        let hb = 0.5 * (h[i] + h[j]);
        let rb = 0.5 * (rho[i] + rho[j]);
        let cb = 0.5 * (thermo.sound_speed[i] + thermo.sound_speed[j]);
        let visc = self.viscosity.pair(&ViscosityPair {
            r_ij: p.r_ij,
            v_ij,
            h_i: hb,
            h_j: hb,
            rho_i: rb,
            rho_j: rb,
            c_i: cb,
            c_j: cb,
            balsara_i: self.balsara[i],
            balsara_j: self.balsara[j],
            grad_v_i: &self.grad_v_lag[i],
            grad_v_j: &self.grad_v_lag[j],
        });
        let mut pi = 0.5 * (visc.pi_i + visc.pi_j);
        if !same && pi > 0.0 && InterfaceCondition::<D>::slips(&cond) {
            pi *= self.reduction(i, j, &v_ij);
        }
        let mut si = self.side::<FULL>(sys, thermo, i, same);
        let mut sj = self.side::<FULL>(sys, thermo, j, same);
        if !same && self.config.interface_stress == InterfaceStress::Averaged {
            let r_hat = p.r_ij * p.inv_r;
            let pair = self.stress_pair(sys, i, j, &r_hat);
            let ni = self.normal_or(i, &r_hat);
            let nj = self.normal_or(j, &r_hat);
            let star = cond.stress(&pair, &si, &sj, &ni, &nj);
            si = star;
            sj = star;
        }
        let (g_i, g_j) = self.gradients(i, p);
        let inv = 1.0 / (rho[i] * rho[j]);
        let apply = |s: &SideStress<D>, g: &Vector<D>| -> Vector<D> {
            let mut f = -(g * s.p);
            if let Some(t) = &s.s {
                f += t.as_tensor() * g;
            }
            f * inv - g * (0.5 * pi)
        };
        PairAccel {
            g_i,
            g_j,
            a_i: apply(&si, &g_i),
            a_j: apply(&sj, &g_j),
            q_i: pi * rho[i] * rho[j],
            q_j: pi * rho[j] * rho[i],
            same,
            cond,
        }
    }

    /// The kernel gradients (Ĝ_i, Ĝ_j) of the pair's momentum, continuity and consistent work:
    /// (M̃_i⁻ᵀ∇W_i, M̃_j⁻ᵀ∇W_j) under the linear correction (spec §1.4, 1.5f), else
    /// (∇W_i, ∇W_j). Seen from j the pair is (Ĝ_j', Ĝ_i') = (−Ĝ_j, −Ĝ_i) bitwise (C·(−g) =
    /// −(C·g) exactly), so the pair terms stay antisymmetric and momentum and the compatible
    /// energy stay conserved to round-off.
    #[inline(always)]
    fn gradients(&self, i: usize, p: &Pair<D>) -> (Vector<D>, Vector<D>) {
        if self.corr.is_empty() {
            (p.grad_i, p.grad_j)
        } else {
            (self.corr[i] * p.grad_i, self.corr[p.j] * p.grad_j)
        }
    }

    /// The linear gradient correction's C_i = M̃_i⁻ᵀ (spec §1.4):
    /// M̃_i = −Σ_j V_j r_ij ⊗ ∇W_i over all neighbours, so that Σ_j V_j (f_j − f_i) C_i∇W_i
    /// is exactly ∇f for a linear field f; C_i = I where M̃_i is near singular (det ≤ 1e-2)
    /// or i has at most 2^D neighbours, as the reference code does. Ghosts take their
    /// owner's C, reflected like any tensor. Returns M̃ of the real particles (`None` without
    /// the correction): it is also the M of the force pass's velocity gradient (the same
    /// weights, pairs and order, so the same bits), which then does not sum it again.
    fn correction_matrices(
        &self,
        sys: &HydroSystem<'_, D>,
        geo: &PairGeometry<'_, D, K>,
        corr: &mut Vec<Tensor<D>>,
    ) -> Option<Vec<Tensor<D>>> {
        if !self.config.linear_correction {
            corr.clear();
            return None;
        }
        let vol = &self.vol;
        let n_real = sys.n_real;
        // The last evaluation's storage is reused: every entry is overwritten below.
        corr.resize(sys.particles.len(), Tensor::<D>::identity());
        // (M̃, neighbour count) of one side, seen from that side, in a symmetric pass.
        let shape = (sys.particles.len(), n_real);
        let zero = (Tensor::<D>::zeros(), 0usize);
        let sums = pair_sums(geo, self.cache.chunk, shape, zero, |acc, _, p| {
            acc.0 -= (p.r_ij * p.grad_i.transpose()) * vol[p.j];
            acc.1 += 1;
        });
        corr[..n_real]
            .par_iter_mut()
            .zip(&sums)
            .for_each(|(c, &(m, n_nb))| {
                let id = Tensor::<D>::identity();
                *c = if n_nb > (1 << D) && Dim::<D>::determinant(&m) > 1e-2 {
                    Dim::<D>::inverse(&m).map_or(id, |mi| mi.transpose())
                } else {
                    id
                };
            });
        sys.ghosts.copy_tensor(n_real, corr);
        Some(sums.into_par_iter().map(|(m, _)| m).collect())
    }

    #[inline(always)]
    fn normal_or(&self, k: usize, r_hat: &Vector<D>) -> Vector<D> {
        match self.normal_lag.get(k) {
            Some(n) if *n != Vector::<D>::zeros() => *n,
            _ => *r_hat,
        }
    }

    /// The pair description needed by the interface stress (densities only matter there).
    #[inline(always)]
    fn stress_pair(
        &self,
        sys: &HydroSystem<'_, D>,
        i: usize,
        j: usize,
        r_hat: &Vector<D>,
    ) -> InterfacePair<D> {
        let rho = sys.particles.rho();
        InterfacePair {
            r_hat: *r_hat,
            v_i: Vector::<D>::zeros(),
            v_j: Vector::<D>::zeros(),
            rho_i: rho[i],
            rho_j: rho[j],
            vol_i: 0.0,
            vol_j: 0.0,
            modulus_i: 0.0,
            modulus_j: 0.0,
            shear_i: 0.0,
            shear_j: 0.0,
            grad_i: 0.0,
            grad_j: 0.0,
            p_i: 0.0,
            p_j: 0.0,
        }
    }

    /// Interface velocities (v*_i, v*_j) of a pair from the velocity field `vl`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn interface_velocities<const FULL: bool>(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        i: usize,
        p: &Pair<D>,
        vl: &[Vector<D>],
        same: bool,
        cond: ConditionKind,
    ) -> (Vector<D>, Vector<D>) {
        let part = sys.particles;
        let (rho, mass) = (part.rho(), part.mass());
        let j = p.j;
        let (vi, vj) = (vl[i], vl[j]);
        let method = self.config.interface_state;
        let stab = match self.config.density_diffusion {
            config::DensityDiffusion::VelocityInterface { coefficient } if coefficient > 0.0 => {
                Some(coefficient)
            }
            _ => None,
        };
        let interface = FULL && !same && self.multi_on() && method != InterfaceMethod::None;
        if !interface && stab.is_none() {
            // Same material: the mean velocity (paper §III-B); f_ij → 1.
            let m = (vi + vj) * 0.5;
            return (m, m);
        }
        let r_hat = p.r_ij * p.inv_r;
        let recon = if self.need_grad_p() {
            self.reconstruct(&thermo.pressure, i, j, &p.r_ij)
        } else {
            (thermo.pressure[i], thermo.pressure[j])
        };
        let (mut vsi, mut vsj) = if interface {
            let pair = InterfacePair {
                r_hat,
                v_i: vi,
                v_j: vj,
                rho_i: rho[i],
                rho_j: rho[j],
                vol_i: mass[i] / rho[i],
                vol_j: mass[j] / rho[j],
                modulus_i: self.modulus[i],
                modulus_j: self.modulus[j],
                shear_i: self.shear[i],
                shear_j: self.shear[j],
                grad_i: p.grad_i.norm(),
                grad_j: p.grad_j.norm(),
                p_i: recon.0,
                p_j: recon.1,
            };
            let state = method.state(&pair);
            if self.config.slip_reconstruction {
                cond.velocities(&pair, &state)
            } else {
                NoSlip.velocities(&pair, &state)
            }
        } else {
            let m = (vi + vj) * 0.5;
            (m, m)
        };
        if let Some(c_rho) = stab {
            // Velocity-interface stabilisation (spec §1.5i): pressure diffusion through the
            // continuity equation; moves v* away from the higher-pressure side.
            let (ci, cj) = (thermo.sound_speed[i], thermo.sound_speed[j]);
            if ci > TINY && cj > TINY {
                let cb = 0.5 * (ci + cj);
                // coeff·c̄ with coeff = C_ρ(1 + clamp(v_ij·r̂/c̄, −1, 0)) written as
                // C_ρ(c̄ + clamp(v_ij·r̂, −c̄, 0)): the same value without a division.
                let coeff_c = if same {
                    c_rho * (cb + (vi - vj).dot(&r_hat).clamp(-cb, 0.0))
                } else if method == InterfaceMethod::Hllc {
                    0.0
                } else {
                    cb
                };
                let jump =
                    ((recon.1 - recon.0) / (self.modulus[i] + self.modulus[j])).clamp(-0.25, 0.25);
                let shift = r_hat * (coeff_c * jump);
                vsi += shift;
                vsj += shift;
            }
        }
        (vsi, vsj)
    }

    /// The compatible-energy shares of pair (i, j) for i and for j, each affine in the pair
    /// work w = v_ij^½·A_ij: share = α w + β (diffusion `d` included), from the consistent
    /// works e_i, e_j; returns [α_i, β_i, α_j, β_j]. Paper eq. 13: f_ij = w/(e_i + e_j), share
    /// e_i f_ij = (e_i/Σe) w, where Σe is not too small (else the defect split); spec §1.7:
    /// e_i + w_i (w − Σe), w_i + w_j = 1 exactly (computed in index order). [α_j, β_j] are the
    /// bits j's own view (j, i, e_j, e_i, −d) would give; the two shares sum to w up to
    /// round-off.
    #[inline(always)]
    fn partition(&self, i: usize, j: usize, e_i: f64, e_j: f64, d: f64) -> [f64; 4] {
        let sum = e_i + e_j;
        let paper = self.config.energy_partition == EnergyPartition::PaperFij;
        if paper && sum != 0.0 && sum.abs() > FIJ_GUARD * (e_i.abs() + e_j.abs()) {
            [e_i / sum, d, e_j / sum, -d]
        } else {
            let (ea, eb) = if i < j { (e_i, e_j) } else { (e_j, e_i) };
            let wa = (ea.abs() + TINY) / (ea.abs() + eb.abs() + 2.0 * TINY);
            let (w_i, w_j) = if i < j {
                (wa, 1.0 - wa)
            } else {
                (1.0 - wa, wa)
            };
            [w_i, (e_i - w_i * sum) + d, w_j, (e_j - w_j * sum) - d]
        }
    }

    /// What both the force loop and the compatible pass compute of a pair: the accelerations,
    /// the interface velocities, the energy diffusion `d` and i's consistent work
    /// e_i = −2 a_i·(v_i − v*_i) (eq. 12, sign corrected).
    #[inline(always)]
    fn pair_core<const FULL: bool>(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        i: usize,
        p: &Pair<D>,
        vl: &[Vector<D>],
    ) -> PairCore<D> {
        let pa = self.accel::<FULL>(sys, thermo, i, p);
        let (vsi, vsj) = self.interface_velocities::<FULL>(sys, thermo, i, p, vl, pa.same, pa.cond);
        let d = if pa.same {
            self.energy_diffusion(sys, thermo, i, p, vl)
        } else {
            0.0
        };
        let e_i = -2.0 * pa.a_i.dot(&(vl[i] - vsi));
        PairCore {
            pa,
            vsi,
            vsj,
            d,
            e_i,
            vij2: (sys.particles.vel()[i] - sys.particles.vel()[p.j]).norm_squared(),
        }
    }

    /// j's consistent work e_j = −2 a_j·(v*_j − v_j) of a pair seen from i: the bits j's own
    /// `pair_core` gives as its e_i ((−a)·(v − v*) = a·(v* − v) termwise, exactly).
    #[inline(always)]
    fn e_j(j: usize, c: &PairCore<D>, vl: &[Vector<D>]) -> f64 {
        -2.0 * c.pa.a_j.dot(&(c.vsj - vl[j]))
    }

    /// What the compatible pass keeps of a pair seen from i: A_ij = −(a_i + a_j), then the
    /// shares' (α, β) of i and of j (j's view of the pair, for the symmetric pass): with the
    /// paper's f_ij partition [α_i, β_i, α_j, β_j]; with the defect split [α_lo, β_i, β_j],
    /// α_lo the weight of the lower index, the other weight being 1 − α_lo with the bits
    /// `partition` gives it (so the pair costs [`Self::cache_stride`] = D + 3 numbers, not
    /// D + 4: one f64 less per cached pair). [`Self::share`] reads either layout.
    #[inline(always)]
    fn compatible_values(
        &self,
        i: usize,
        j: usize,
        c: &PairCore<D>,
        vl: &[Vector<D>],
        buf: &mut Vec<f64>,
    ) {
        buf.extend_from_slice((-(c.pa.a_i + c.pa.a_j)).as_slice());
        self.pack_shares(i, j, c.e_i, Self::e_j(j, c, vl), c.d, buf);
    }

    /// The shares' part of [`Self::compatible_values`]: `partition(i, j, e_i, e_j, d)` in the
    /// layout [`Self::share`] reads.
    #[inline(always)]
    fn pack_shares(&self, i: usize, j: usize, e_i: f64, e_j: f64, d: f64, buf: &mut Vec<f64>) {
        let [w_i, b_i, w_j, b_j] = self.partition(i, j, e_i, e_j, d);
        if self.split_weights() {
            buf.extend_from_slice(&[if i < j { w_i } else { w_j }, b_i, b_j]);
        } else {
            buf.extend_from_slice(&[w_i, b_i, w_j, b_j]);
        }
    }

    /// Whether every pair's weights are w and 1 − w (the defect split): the cache then keeps
    /// one weight per pair.
    #[inline(always)]
    fn split_weights(&self) -> bool {
        self.config.energy_partition == EnergyPartition::DefectSplit
    }

    /// Numbers per pair in [`Self::compatible_values`].
    fn cache_stride(&self) -> usize {
        D + if self.split_weights() { 3 } else { 4 }
    }

    /// `me`'s share (α, β) of a pair from its [`Self::compatible_values`] `e` (visited from
    /// `me` unless `from_j`, `ot` the other particle): the values `partition` gave `me`.
    #[inline(always)]
    fn share(&self, me: usize, ot: usize, e: &[f64], from_j: bool) -> (f64, f64) {
        if self.split_weights() {
            let lo = e[D];
            // `partition`: the lower index gets w_lo, the other 1 − w_lo (the same expression).
            let w = if me < ot { lo } else { 1.0 - lo };
            (w, e[D + 1 + from_j as usize])
        } else {
            let k = if from_j { D + 2 } else { D };
            (e[k], e[k + 1])
        }
    }

    /// Energy diffusion per unit partner mass (paper eq. 23), antisymmetric under i ↔ j.
    #[inline(always)]
    fn energy_diffusion(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        i: usize,
        p: &Pair<D>,
        vl: &[Vector<D>],
    ) -> f64 {
        let cu = self.config.energy_diffusion;
        if cu <= 0.0 {
            return 0.0;
        }
        let part = sys.particles;
        let (u, rho, h) = (part.u(), part.rho(), part.h());
        let j = p.j;
        let cb = 0.5 * (thermo.sound_speed[i] + thermo.sound_speed[j]);
        let c = if self.config.diffusion_approach_limit {
            (cb + (vl[i] - vl[j]).dot(&p.r_ij) * p.inv_r)
                .min(cb)
                .max(0.0)
        } else {
            cb
        };
        let hb = 0.5 * (h[i] + h[j]);
        let gbar = (p.grad_i + p.grad_j) * 0.5;
        let rb = 0.5 * (rho[i] + rho[j]);
        -cu * (u[j] - u[i]) * c * hb * p.r_ij.dot(&gbar) / (rb * (p.r * p.r + DIFF_EPS2 * hb * hb))
    }

    /// The velocity field continuity and the consistent work use in the last evaluation.
    fn loop_velocities<'a>(&'a self, sys: &HydroSystem<'a, D>) -> &'a [Vector<D>] {
        if self.config.half_step_velocity && self.v_loop.len() == sys.particles.len() {
            &self.v_loop
        } else {
            sys.particles.vel()
        }
    }
}

impl<const D: usize, K: Kernel<D>, Q: ArtificialViscosity<D>> Fsisph<D, K, Q>
where
    Dim<D>: Dimension<D>,
{
    /// Note in the step's undo record which lagged fields the evaluation about to start
    /// promotes (a field with a last value of the real particles' length).
    fn record_promotion(&mut self, n_real: usize) {
        let lens = [
            self.grad_v_next.len(),
            self.normal_next.len(),
            self.grad_p_next.len(),
            self.smooth_next.len(),
        ];
        self.step_undo = match self.step_undo {
            StepUndo::Armed if lens.iter().all(|&l| l == 0 || l == n_real) => StepUndo::Promoted {
                n_real,
                fields: lens.map(|l| l == n_real),
            },
            StepUndo::Off => StepUndo::Off,
            _ => StepUndo::Lost,
        };
    }

    /// Undo a [`UndoScope::NextEvaluation`] step (see [`StepUndo`]); outside one (`Off`),
    /// restore the integrator's copy `saved`.
    fn undo_promotion(&mut self, saved: &[f64]) -> Result<(), HydroError> {
        fn back<T>(lag: &mut Vec<T>, next: &mut Vec<T>, promoted: bool, n_real: usize) {
            if promoted {
                std::mem::swap(lag, next);
                next.truncate(n_real);
            } else {
                next.clear();
            }
            lag.clear();
        }
        match std::mem::replace(&mut self.step_undo, StepUndo::Off) {
            StepUndo::Off => return self.restore_state(saved),
            StepUndo::Armed => {}
            StepUndo::Promoted { n_real, fields } => {
                back(
                    &mut self.grad_v_lag,
                    &mut self.grad_v_next,
                    fields[0],
                    n_real,
                );
                back(
                    &mut self.normal_lag,
                    &mut self.normal_next,
                    fields[1],
                    n_real,
                );
                back(
                    &mut self.grad_p_lag,
                    &mut self.grad_p_next,
                    fields[2],
                    n_real,
                );
                back(
                    &mut self.smooth_lag,
                    &mut self.smooth_next,
                    fields[3],
                    n_real,
                );
                // Recomputed by the next evaluation before anything reads them; emptied so
                // that nothing (a checkpoint) keeps the undone evaluation's values.
                self.v_loop.clear();
                self.corr.clear();
                self.balsara.clear();
            }
            StepUndo::Lost => {
                return Err(HydroError::Undo {
                    reason: "FSISPH undoes one evaluation per RK2 step and this step made two",
                });
            }
        }
        self.cache.clear();
        Ok(())
    }

    /// The lagged fields of the last evaluation (spec §1.2: interface fields lag by one
    /// evaluation; §2.2 for the viscosity's gradient): with `promote`, the last evaluation's
    /// fields become the current copies (at the start of an evaluation); always, the copies
    /// are sized to the particles with ghosts as copies of their owners and the Balsara
    /// factors follow from the current gradient copy.
    fn lagged_fields(&mut self, sys: &HydroSystem<'_, D>, thermo: &Thermo, promote: bool) {
        let n_real = sys.n_real;
        let n = sys.particles.len();
        if promote {
            self.record_promotion(n_real);
            lag_promote(sys, &mut self.grad_v_lag, &mut self.grad_v_next);
        } else {
            self.grad_v_lag.resize(n, Tensor::<D>::zeros());
            sys.ghosts.copy_tensor(n_real, &mut self.grad_v_lag);
        }
        for (lag, next) in [
            (&mut self.normal_lag, &mut self.normal_next),
            (&mut self.grad_p_lag, &mut self.grad_p_next),
        ] {
            if promote && next.len() == n_real {
                std::mem::swap(lag, next);
                next.clear();
            }
            lag.resize(n, Vector::<D>::zeros());
            sys.ghosts.copy_vector(n_real, lag);
        }
        if promote && self.smooth_next.len() == n_real {
            std::mem::swap(&mut self.smooth_lag, &mut self.smooth_next);
            self.smooth_next.clear();
        }
        self.smooth_lag.resize(n, 0.0);
        sys.ghosts.copy_scalar(n_real, &mut self.smooth_lag);
        balsara_factors(
            &self.viscosity,
            &self.grad_v_lag,
            &thermo.sound_speed,
            sys.particles.h(),
            &mut self.balsara,
        );
    }
}

impl<const D: usize, K: Kernel<D>, Q: ArtificialViscosity<D>> Formulation<D> for Fsisph<D, K, Q>
where
    Dim<D>: Dimension<D>,
{
    fn name(&self) -> &'static str {
        "fsisph"
    }

    fn memory_bytes(&self) -> usize {
        let (t, v) = (
            std::mem::size_of::<Tensor<D>>(),
            std::mem::size_of::<Vector<D>>(),
        );
        8 * (self.modulus.capacity()
            + self.shear.capacity()
            + self.balsara.capacity()
            + self.smooth_lag.capacity()
            + self.smooth_next.capacity()
            + self.inv_h.capacity()
            + self.vol.capacity())
            + t * (self.grad_v_lag.capacity() + self.grad_v_next.capacity() + self.corr.capacity())
            + v * (self.normal_lag.capacity()
                + self.normal_next.capacity()
                + self.grad_p_lag.capacity()
                + self.grad_p_next.capacity()
                + self.v_loop.capacity())
            + self.cache.bytes()
    }

    fn kernel_extent(&self) -> f64 {
        self.kernel.extent()
    }

    /// FSI summation density (spec §1.8) for materials with summation density: neighbours of
    /// another material count with i's own mass; continuity materials keep their ρ.
    fn pre_step(&mut self, sys: &HydroSystem<'_, D>, rho: &mut [f64]) -> Result<(), HydroError> {
        // 1/h per particle instead of a division per pair (the same bits).
        crate::engine::fill_inv_h(sys.particles.h(), &mut self.inv_h);
        let geo = PairGeometry::of(sys, &self.kernel).with_inv_h(&self.inv_h);
        summation_density(sys, &geo, true, false, self.cache.chunk, rho);
        Ok(())
    }

    fn update_aux(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        self.resolve(sys)?;
        let n = sys.particles.len();
        let n_real = sys.n_real;
        thermo.resize(n);
        evaluate_eos(
            sys.particles,
            sys.materials,
            n,
            &mut thermo.pressure,
            &mut thermo.sound_speed,
        )?;
        let part = sys.particles;
        let (rho, u, mat) = (part.rho(), part.u(), part.material());
        let mats: Vec<&crate::material::Material> =
            sys.materials.iter().map(|(_, _, m)| m).collect();
        self.strength = part.has_strength() && self.solid.iter().any(|&s| s);
        let plastic = part.plastic_strain();
        // Moduli (spec §1.5, §6): K* = max(K, tiny) + 4μ/3, μ from the strength model; the
        // signal speed of a solid is the longitudinal one, √(K*/ρ).
        let moduli: Vec<(f64, f64)> = (0..n)
            .into_par_iter()
            .map(|i| {
                let m = mats[mat[i].index()];
                let k = m.eos.bulk_modulus(rho[i], u[i]).max(TINY);
                let mu = match (&m.strength, self.strength && m.is_solid()) {
                    (Some(s), true) => {
                        let mut st = StrengthState::new(rho[i], u[i], thermo.pressure[i]);
                        if let Some(e) = plastic {
                            st.plastic_strain = e[i];
                        }
                        s.shear_modulus(&st).max(0.0)
                    }
                    _ => 0.0,
                };
                (k + 4.0 / 3.0 * mu, mu)
            })
            .collect();
        self.modulus.resize(n, 0.0);
        self.shear.resize(n, 0.0);
        for (i, (k, mu)) in moduli.into_iter().enumerate() {
            self.modulus[i] = k;
            self.shear[i] = mu;
            if mu > 0.0 {
                thermo.sound_speed[i] = (k / rho[i]).sqrt();
            }
        }
        let first = mat[..n_real].first().copied();
        self.multi = mat[..n_real].iter().any(|&m| Some(m) != first);
        if self.multi && !INTERFACE_CODE {
            let other = mat[..n_real].iter().find(|&&m| Some(m) != first);
            let name = other
                .and_then(|&m| sys.materials.iter().find(|(id, _, _)| *id == m))
                .map_or_else(String::new, |(_, name, _)| name.to_string());
            return Err(HydroError::UnsupportedMaterial {
                formulation: "fsisph",
                material: name,
                reason: "a second material needs the interface code, and this build has none \
                         (cargo feature `interface` is off)"
                    .into(),
            });
        }
        // Size the lagged fields to the current particles (ghosts as owner copies) without
        // promoting: promotion happens at the start of `evaluate`, so the passes before it see
        // exactly what the last evaluation used, however often these fields are refreshed.
        self.lagged_fields(sys, thermo, false);
        Ok(())
    }

    fn evaluate(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        out: &mut Derivatives<D>,
    ) -> Result<(), HydroError> {
        self.lagged_fields(sys, thermo, true);
        let n_real = sys.n_real;
        let n = sys.particles.len();
        if out.len() != n_real {
            *out = Derivatives::zeros(n_real);
        }
        crate::engine::fill_inv_h(sys.particles.h(), &mut self.inv_h);
        let geo = PairGeometry::of(sys, &self.kernel).with_inv_h(&self.inv_h);
        let part = sys.particles;
        let (mass, rho, vel, h, mat) = (
            part.mass(),
            part.rho(),
            part.vel(),
            part.h(),
            part.material(),
        );
        let full = self.full_physics();
        self.vol.clear();
        self.vol.extend(mass.iter().zip(rho).map(|(m, r)| m / r));
        let mut corr = std::mem::take(&mut self.corr);
        let m_tilde = self.correction_matrices(sys, &geo, &mut corr);
        self.corr = corr;
        // Paper eq. 10: v^½ = v + v̇ Δt/2 from a first acceleration pass.
        if self.config.half_step_velocity {
            let this = &*self;
            let mut acc: Vec<Vector<D>> = (0..n_real)
                .into_par_iter()
                .map(|i| {
                    let mut dv = Vector::<D>::zeros();
                    geo.for_each_pair(i, |p| {
                        let pa = if full {
                            this.accel::<true>(sys, thermo, i, p)
                        } else {
                            this.accel::<false>(sys, thermo, i, p)
                        };
                        dv += (pa.a_i + pa.a_j) * mass[p.j];
                    });
                    dv
                })
                .collect();
            acc.resize(n, Vector::<D>::zeros());
            sys.ghosts.copy_vector(n_real, &mut acc);
            let half = 0.5 * f64::from_bits(self.dt_hint.load(Ordering::Relaxed));
            self.v_loop = (0..n).map(|i| vel[i] + acc[i] * half).collect();
        } else {
            self.v_loop.clear();
        }
        let mut cache = std::mem::take(&mut self.cache);
        // The velocity gradient goes straight into the copy the next evaluation reads (emptied
        // by the promotion above, its storage kept).
        let mut grad_v = std::mem::take(&mut self.grad_v_next);
        grad_v.clear();
        grad_v.resize(n_real, Tensor::<D>::zeros());
        let this = &*self;
        let vol = &this.vol;
        let vl = this.loop_velocities(sys);
        let cd = match this.config.density_diffusion {
            config::DensityDiffusion::Conservative { coefficient } => coefficient,
            _ => 0.0,
        };
        let multi = this.multi_on();
        let strength = this.strength_on();
        let smooth = multi && this.config.viscosity_reduction == ViscosityReduction::Ramped;
        let need_gp = this.need_grad_p();
        let have_m = m_tilde.is_some();
        // One side's sums of a pair, seen from `me` (`p` and `core` seen from `me`): one
        // expression for both sides, so a pair visited once gives j exactly the bits of j's
        // own visit (engine::PairCache::evaluate_sym_chunked). With the cache, the visit from
        // i also keeps what the compatible pass needs of both sides (`compatible_values`).
        // The loop is instantiated twice (`FULL` true / false, see `full_physics`).
        macro_rules! visit {
            ($full:literal) => {{
                let (multi, strength, smooth) =
                    ($full && multi, $full && strength, $full && smooth);
                let side = SideSums {
                    sys,
                    thermo,
                    mass,
                    rho,
                    h,
                    vel,
                    vl,
                    vol,
                    normal_lag: &this.normal_lag,
                    cd,
                    have_m,
                    strength,
                    need_gp,
                    multi,
                    smooth,
                };
                move |i: usize,
                      p: &Pair<D>,
                      acc_i: &mut Acc<D>,
                      acc_j: Option<&mut Acc<D>>,
                      cache: Option<&mut Vec<f64>>| {
                    let core = this.pair_core::<$full>(sys, thermo, i, p, vl);
                    if let Some(c) = cache {
                        this.compatible_values(i, p.j, &core, vl, c);
                    }
                    side.add(acc_i, i, p, &core);
                    if let Some(acc_j) = acc_j {
                        let cj = core.seen_from_j(Self::e_j(p.j, &core, vl));
                        side.add(acc_j, p.j, &p.seen_from_j(i), &cj);
                    }
                }
            }};
        }
        // The accumulators (up to ~0.5 KB per particle in 3-D) exist one chunk at a time:
        // each chunk is finished into the outputs before the next is evaluated.
        let stress = part.stress().unwrap_or(&[]);
        let mut dsdt = strength.then(|| vec![SymTensor::<D>::zeros(); n_real]);
        let mut normal_next = Vec::with_capacity(if multi { n_real } else { 0 });
        let mut smooth_next = Vec::with_capacity(if multi { n_real } else { 0 });
        let mut grad_p_next = Vec::with_capacity(if need_gp { n_real } else { 0 });
        let mut n_iface = 0usize;
        let out_ref = &mut *out;
        let sink = |lo: usize, mut accs: Vec<Acc<D>>| {
            if let Some(m) = &m_tilde {
                // M of the velocity gradient: the correction pass's M̃ (see there).
                for (a, m) in accs.iter_mut().zip(&m[lo..]) {
                    a.kin.m = *m;
                }
            }
            finish_kinematics(
                sys,
                &this.ideal_h,
                lo,
                &accs,
                |a| &a.kin,
                |_| 1.0,
                &mut grad_v,
                out_ref,
            );
            for (k, a) in accs.iter().enumerate() {
                let i = lo + k;
                out_ref.dvdt[i] = a.dv;
                out_ref.dudt[i] = a.du;
                // Eq. 11 with the corrected sign (spec §1.12 item 1), plus eq. 22.
                out_ref.drhodt[i] = 2.0 * rho[i] * a.div + a.drho_diff;
            }
            n_iface += accs.iter().map(|a| a.n_iface).sum::<usize>();
            if let Some(dsdt) = dsdt.as_mut() {
                dsdt[lo..lo + accs.len()]
                    .par_iter_mut()
                    .zip(&accs)
                    .enumerate()
                    .for_each(|(k, (ds, a))| {
                        let i = lo + k;
                        if !this.solid[mat[i].index()] {
                            return;
                        }
                        // Same-material velocity gradient, locally corrected (spec §1.6), then
                        // the Jaumann rate (paper eq. 7 with its corrections, spec §6).
                        let det = Dim::<D>::determinant(&a.m_loc);
                        let l = if a.kin.n_nb > (1 << D) && det.abs() > 1e-2 {
                            Dim::<D>::inverse(&a.m_loc).map_or(a.a_loc, |mi| a.a_loc * mi)
                        } else {
                            a.a_loc
                        };
                        *ds = jaumann_rate(&l, &stress[i], this.shear[i]);
                    });
            }
            if multi {
                normal_next.extend(accs.iter().map(|a| {
                    let nn = a.normal.norm();
                    if nn > 0.0 { a.normal / nn } else { a.normal }
                }));
                smooth_next.extend(accs.iter().map(|a| {
                    if a.sm_den > 0.0 {
                        a.sm_num / a.sm_den
                    } else {
                        0.0
                    }
                }));
            }
            if need_gp {
                // ∇P = M̃⁻ᵀ ∇P̃ (spec §1.4), exact for a linear pressure field.
                grad_p_next.extend(accs.iter().map(|a| {
                    if a.kin.n_nb > (1 << D) && Dim::<D>::determinant(&a.kin.m).abs() > 1e-2 {
                        Dim::<D>::inverse(&a.kin.m).map_or(a.gp, |mi| mi.transpose() * a.gp)
                    } else {
                        a.gp
                    }
                }));
            }
        };
        let pc = this.config.pair_cache;
        let zero = Acc::<D>::default();
        // The interface and strength paths compiled in (`full`) or out of the pair visit.
        if full {
            cache.evaluate_sym_chunked(&geo, pc, (n, n_real), None, zero, visit!(true), sink);
        } else {
            cache.evaluate_sym_chunked(&geo, pc, (n, n_real), None, zero, visit!(false), sink);
        }
        self.cache = cache;
        self.interface_pairs.store(n_iface, Ordering::Relaxed);
        out.dsdt = dsdt;
        if multi {
            self.normal_next = normal_next;
            self.smooth_next = smooth_next;
        } else {
            self.normal_next.clear();
            self.smooth_next.clear();
            self.normal_lag
                .iter_mut()
                .for_each(|x| *x = Vector::<D>::zeros());
        }
        if need_gp {
            self.grad_p_next = grad_p_next;
        } else {
            self.grad_p_next.clear();
        }
        self.grad_v_next = grad_v;
        kinematics::check_derivatives(sys, out)
    }

    fn compatible_dudt(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        v_half: &[Vector<D>],
        _dudt0: &[f64],
        out: &mut [f64],
    ) {
        let geo = PairGeometry::of(sys, &self.kernel);
        let mass = sys.particles.mass();
        let vl = self.loop_velocities(sys);
        // Pair work per unit mass product with the time-centred velocities:
        // m_i u̇_i + m_j u̇_j = m_i m_j v_ij^½·A_ij, A_ij = −(a_i + a_j); i's share is
        // α w + β (`partition`). Cached per pair: A_ij and the shares (`compatible_values`).
        macro_rules! pass {
            ($full:literal) => {
                self.cache.compatible_sym(
                    &geo,
                    (sys.particles.len(), sys.n_real),
                    self.cache_stride(),
                    out,
                    |i, p, buf| {
                        let core = self.pair_core::<$full>(sys, thermo, i, p, vl);
                        self.compatible_values(i, p.j, &core, vl, buf);
                    },
                    |me, ot, e, from_j| {
                        // Values of the visit from i: A_ij, then the shares of i and j;
                        // A_ji = −A_ij bitwise.
                        let a = Vector::<D>::from_column_slice(&e[..D]);
                        let a = if from_j { -a } else { a };
                        let work = (v_half[me] - v_half[ot]).dot(&a);
                        let (w, beta) = self.share(me, ot, e, from_j);
                        mass[ot] * (w * work + beta)
                    },
                )
            };
        }
        if self.full_physics() {
            pass!(true)
        } else {
            pass!(false)
        }
    }

    fn save_state_into(&self, out: &mut Vec<f64>) {
        // [tensor fields (grad_v lag/next)] then vectors/scalars with length prefixes.
        out.clear();
        // The exact length, so that the first save allocates once (no doubling).
        let (dd, vecs) = (
            D * D,
            [&self.normal_lag, &self.normal_next, &self.grad_p_lag],
        );
        out.reserve_exact(
            3 + (self.grad_v_lag.len() + self.grad_v_next.len()) * dd
                + vecs.iter().map(|v| 1 + v.len() * D).sum::<usize>()
                + 1
                + self.grad_p_next.len() * D
                + 2
                + self.smooth_lag.len()
                + self.smooth_next.len()
                + 1
                + self.v_loop.len() * D
                + 1
                + self.corr.len() * dd,
        );
        kinematics::save_tensors(out, &[&self.grad_v_lag, &self.grad_v_next]);
        let mut push_vecs = |v: &Vec<Vector<D>>| {
            out.push(v.len() as f64);
            for x in v {
                out.extend_from_slice(x.as_slice());
            }
        };
        push_vecs(&self.normal_lag);
        push_vecs(&self.normal_next);
        push_vecs(&self.grad_p_lag);
        push_vecs(&self.grad_p_next);
        for s in [&self.smooth_lag, &self.smooth_next] {
            out.push(s.len() as f64);
            out.extend_from_slice(s);
        }
        // The half-step velocities of the last evaluation (eq. 10): the compatible passes
        // after it (a leapfrog kick after a restart) read them.
        out.push(self.v_loop.len() as f64);
        for x in &self.v_loop {
            out.extend_from_slice(x.as_slice());
        }
        // The linear correction of the last evaluation: a compatible pass after a restart
        // that has to recompute its pairs (a leapfrog kick) needs it. Last, so checkpoints
        // written before it existed (which end after v_loop) still load.
        out.push(self.corr.len() as f64);
        for t in &self.corr {
            out.extend_from_slice(t.as_slice());
        }
    }

    /// Leapfrog (`Full`): the integrator's copy of the whole state. RK2 (`NextEvaluation`):
    /// no copy (`saved` stays empty, ~190 B per particle in 2-D and ~350 B in 3-D less); the
    /// evaluation's promotion is swapped back instead ([`StepUndo`]).
    fn begin_step(&mut self, saved: &mut Vec<f64>, scope: UndoScope) {
        match scope {
            UndoScope::Full => {
                self.step_undo = StepUndo::Off;
                self.save_state_into(saved);
            }
            UndoScope::NextEvaluation => {
                if saved.capacity() > 0 {
                    // A copy of earlier full-scope steps is not needed by this kind.
                    *saved = Vec::new();
                }
                self.step_undo = StepUndo::Armed;
            }
        }
    }

    fn undo_step(&mut self, saved: &[f64]) -> Result<(), HydroError> {
        self.undo_promotion(saved)
    }

    fn restore_state(&mut self, data: &[f64]) -> Result<(), HydroError> {
        self.cache.clear();
        self.step_undo = StepUndo::Off;
        if data.is_empty() {
            for v in [&mut self.grad_v_lag, &mut self.grad_v_next] {
                v.clear();
            }
            for v in [
                &mut self.normal_lag,
                &mut self.normal_next,
                &mut self.grad_p_lag,
                &mut self.grad_p_next,
            ] {
                v.clear();
            }
            self.smooth_lag.clear();
            self.smooth_next.clear();
            self.v_loop.clear();
            self.corr.clear();
            return Ok(());
        }
        let bad = || HydroError::bad_state(data.len());
        if data.len() < 3 {
            return Err(bad());
        }
        let t_len = 3 + (data[1] as usize + data[2] as usize) * D * D;
        if data.len() < t_len {
            return Err(bad());
        }
        let mut t = kinematics::restore_tensors::<D>(&data[..t_len], 2)?;
        let mut rest = &data[t_len..];
        let take_vecs = |rest: &mut &[f64]| -> Result<Vec<Vector<D>>, HydroError> {
            let k = *rest.first().ok_or_else(bad)? as usize;
            if rest.len() < 1 + k * D {
                return Err(bad());
            }
            let v = rest[1..1 + k * D]
                .chunks_exact(D)
                .map(Vector::<D>::from_column_slice)
                .collect();
            *rest = &rest[1 + k * D..];
            Ok(v)
        };
        let normal_lag = take_vecs(&mut rest)?;
        let normal_next = take_vecs(&mut rest)?;
        let grad_p_lag = take_vecs(&mut rest)?;
        let grad_p_next = take_vecs(&mut rest)?;
        let take_s = |rest: &mut &[f64]| -> Result<Vec<f64>, HydroError> {
            let k = *rest.first().ok_or_else(bad)? as usize;
            if rest.len() < 1 + k {
                return Err(bad());
            }
            let v = rest[1..1 + k].to_vec();
            *rest = &rest[1 + k..];
            Ok(v)
        };
        let smooth_lag = take_s(&mut rest)?;
        let smooth_next = take_s(&mut rest)?;
        let v_loop = take_vecs(&mut rest)?;
        let corr = match rest.first() {
            None => Vec::new(),
            Some(&k) => {
                let k = k as usize;
                if rest.len() != 1 + k * D * D {
                    return Err(bad());
                }
                rest[1..]
                    .chunks_exact(D * D)
                    .map(Tensor::<D>::from_column_slice)
                    .collect()
            }
        };
        self.corr = corr;
        self.v_loop = v_loop;
        self.grad_v_next = t.pop().unwrap_or_default();
        self.grad_v_lag = t.pop().unwrap_or_default();
        self.normal_lag = normal_lag;
        self.normal_next = normal_next;
        self.grad_p_lag = grad_p_lag;
        self.grad_p_next = grad_p_next;
        self.smooth_lag = smooth_lag;
        self.smooth_next = smooth_next;
        Ok(())
    }

    fn velocity_gradient(&self) -> &[Tensor<D>] {
        &self.grad_v_next
    }

    fn dt_vote(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        derivs: &Derivatives<D>,
        cfl: f64,
    ) -> DtVote {
        let v = dt_vote_all(sys, thermo, derivs, &self.limits, cfl);
        if v.dt.is_finite() {
            self.set_step_hint(v.dt);
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::test_scene::{
        Built, Passes, check_against_gather, check_next_evaluation_undo, passes, viscosity,
    };
    use sph_kernels::KernelKind;

    fn run(b: &Built, config: &FsisphConfig, chunk: usize, cache: bool) -> Passes {
        let config = FsisphConfig {
            pair_cache: cache,
            ..config.clone()
        };
        let mut f = Fsisph::new(KernelKind::WendlandC4, viscosity(), config).unwrap();
        f.cache.chunk = chunk;
        f.set_step_hint(1e-3);
        passes(b, &mut f)
    }

    /// Chunks of one particle make the symmetric passes a gather; larger chunks compute a
    /// pair inside a chunk once and give j its side (accelerations, works, interface
    /// velocities, diffusion, normals, the compatible split) from i's visit. Both presets
    /// (the paper's half-step velocity and f_ij partition; the HLLC state with the linear
    /// correction and the defect split), two materials so the interface paths run
    /// (tolerances in `assert_matches`).
    #[test]
    fn symmetric_passes_equal_the_gather() {
        let b = Built::new();
        for (name, config) in [
            ("fsisph-paper", FsisphConfig::paper()),
            ("fsisph-hllc", FsisphConfig::hllc()),
        ] {
            check_against_gather(name, |chunk, cache| run(&b, &config, chunk, cache));
        }
    }

    /// An RK2 step (`UndoScope::NextEvaluation`) keeps no copy, and once undone it leaves
    /// the next evaluation exactly as if it had not been tried (`check_next_evaluation_undo`).
    /// Both presets (the paper's half-step velocities; the HLLC state with the linear
    /// correction), two materials so that the normals, smoothing and ∇P fields are promoted,
    /// after no earlier evaluation (nothing to promote), one, and two (the smoothing needs
    /// the last normals to be non-zero).
    #[test]
    fn a_next_evaluation_undo_gives_the_next_evaluation_its_bits() {
        for (name, config) in [
            ("fsisph-paper", FsisphConfig::paper()),
            ("fsisph-hllc", FsisphConfig::hllc()),
        ] {
            let make = || {
                let f = Fsisph::new(KernelKind::WendlandC4, viscosity(), config.clone()).unwrap();
                f.set_step_hint(1e-3);
                f
            };
            check_next_evaluation_undo(name, make, &[0, 1, 2]);
        }
    }

    /// The compatible pass's shares read back from the cache layout are, bit for bit, the
    /// ones `partition` gives each side, for both partitions, both index orders, the guarded
    /// f_ij branch and its defect-split fallback (Σe ≈ 0), and random works: the cache keeps
    /// one weight per pair under the defect split and must lose nothing by it.
    #[test]
    fn cached_shares_are_the_partitions_own() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for config in [FsisphConfig::paper(), FsisphConfig::hllc()] {
            let f = Fsisph::<2, _, _>::new(KernelKind::WendlandC4, viscosity(), config).unwrap();
            for k in 0..2000 {
                let (i, j) = if k % 2 == 0 { (3, 7) } else { (7, 3) };
                let e_i = next() * 10f64.powi((k % 7) - 3);
                // Every fifth pair nearly cancels (the f_ij guard falls back to the split).
                let e_j = if k % 5 == 0 {
                    -e_i * (1.0 + 1e-15 * next())
                } else {
                    next()
                };
                let d = next() * 0.1;
                let [w_i, b_i, w_j, b_j] = f.partition(i, j, e_i, e_j, d);
                let mut buf = vec![0.0; 2]; // stands for A_ij (D = 2)
                f.pack_shares(i, j, e_i, e_j, d, &mut buf);
                assert_eq!(buf.len(), f.cache_stride());
                let (wi, bi) = f.share(i, j, &buf, false);
                let (wj, bj) = f.share(j, i, &buf, true);
                assert_eq!(
                    [wi.to_bits(), bi.to_bits(), wj.to_bits(), bj.to_bits()],
                    [w_i.to_bits(), b_i.to_bits(), w_j.to_bits(), b_j.to_bits()],
                    "pair ({i}, {j}), e = ({e_i}, {e_j}), d = {d}"
                );
            }
        }
    }

    /// The one-division limiter against the textbook per-term form ½(VL(a_i/b) + VL(a_j/b)):
    /// equal to a few ulps (the two forms round differently; 1e-13 relative is ~500 ulps of
    /// headroom for the at most ~10 roundings of either), bitwise symmetric under the swap
    /// i ↔ j, and in [0, 1]; with huge increments the overflow branch stays finite.
    mod limiter {
        use super::super::van_leer_pair;
        use proptest::prelude::*;

        fn per_term(ai: f64, aj: f64, b: f64) -> f64 {
            let vl = |x: f64| {
                if x > 0.0 {
                    (4.0 * x / ((1.0 + x) * (1.0 + x))).min(1.0)
                } else {
                    0.0
                }
            };
            0.5 * (vl(ai / b) + vl(aj / b))
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(512))]
            #[test]
            fn matches_the_per_term_form_and_is_symmetric(
                ai in -1e3f64..1e3,
                aj in -1e3f64..1e3,
                b in prop_oneof![-1e3f64..-1e-6, 1e-6f64..1e3],
                scale_exp in -30i32..30,
            ) {
                let sc = 10f64.powi(scale_exp);
                let (ai, aj, b) = (ai * sc, aj * sc, b * sc);
                let phi = van_leer_pair(ai, aj, b);
                let reference = per_term(ai, aj, b);
                prop_assert!((0.0..=1.0).contains(&phi), "phi {phi}");
                prop_assert!((phi - reference).abs() <= 1e-13 * reference.abs().max(1e-300),
                    "phi {phi} against {reference}");
                prop_assert_eq!(phi.to_bits(), van_leer_pair(-aj, -ai, -b).to_bits());
            }
        }

        #[test]
        fn huge_increments_take_the_per_term_form() {
            let (ai, aj, b) = (3e100, 5e100, 4e100);
            let phi = van_leer_pair(ai, aj, b);
            assert!(phi.is_finite());
            assert!((phi - per_term(ai, aj, b)).abs() <= 1e-13, "{phi}");
            assert_eq!(van_leer_pair(1.0, -2.0, 0.5), per_term(1.0, -2.0, 0.5));
            assert_eq!(van_leer_pair(-1.0, -2.0, 0.5), 0.0);
        }
    }
}

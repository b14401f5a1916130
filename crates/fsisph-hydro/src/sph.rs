//! Classic SPH (spec §3.1): summation density with the grad-h correction, the symmetric
//! momentum equation, compatible energy, a linearly corrected velocity gradient for
//! continuity and the viscosity limiter. XSPH is off by default (the paper's comparison runs
//! all use XSPH = false; spec §9 note 4).

use crate::engine::{PairGeometry, kernel_side, pair_sums, par_fill, pow_d};
use crate::error::HydroError;
use crate::formulation::{
    Derivatives, DtVote, Formulation, HydroSystem, Thermo, UndoScope, owen_weight,
};
use crate::lagged::{Lagged, Undone};
use crate::material::evaluate_eos;
use crate::smoothing::{IdealH, SmoothingConfig};
use crate::viscosity::{ArtificialViscosity, ViscosityPair, ViscousTerms};
use rayon::prelude::*;
use sph_core::{Dim, Dimension, Tensor, Vector};
use sph_kernels::Kernel;

/// Which smoothing length the density sum uses for a neighbour's contribution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DensitySum {
    /// ρ_i = m_i W(0,h_i) + Σ_j m_j W(r_ij, h_j): the reference code's scatter form (spec §3.1).
    /// At N = 100 it reproduces the reference code's planar-Noh density norm (0.0538, quintic
    /// spline, n_perh 1.35) to 0.1 %; the gather form gives 0.071 there.
    #[default]
    Scatter,
    /// ρ_i = Σ_j m_j W(r_ij, h_i) (self included): the textbook gather form, the one the grad-h
    /// derivation assumes.
    Gather,
}

/// Options of classic SPH.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphConfig {
    /// Grad-h correction Ω (spec §3.1; default on).
    pub grad_h: bool,
    /// XSPH coefficient ε (0 = off, the default; 1 = the reference code's full strength).
    pub xsph: f64,
    /// Density-sum form (default: the reference code's scatter form).
    #[serde(default)]
    pub density_sum: DensitySum,
    /// Smoothing-length update settings (n_perh also sets the time-step length scale).
    pub smoothing: SmoothingConfig,
    /// Keep each pair's scalar s_ij (Δ_ij = s_ij r_ij) from the evaluation for the
    /// compatible-energy pass instead of recomputing the kernel and viscosity there: the same
    /// bits either way, about a quarter less time per RK2 step (2-D 256², 1 thread, 2026-12-19:
    /// 3.36 → 2.56 CPU-µs per particle-step), for 8 bytes per computed pair (a pair inside a
    /// chunk once: ~226 bytes per particle at ~50 neighbours). On by default since
    /// 2026-12-20, when the integrator's and this formulation's per-step copies were cut
    /// enough for a 2-D run with the cache to stay within 1 KiB per particle (arrays 996 B at
    /// 256², 980 B and 1 011 B peak resident at 10⁶; docs/performance.md). `false` gives the
    /// memory back (770 B at 256²).
    #[serde(default)]
    pub pair_cache: bool,
    /// Count neighbours of another material in the density sum with i's own mass (the
    /// reference code's multi-material choice, spec §3.1: no smearing of ρ across a
    /// contact) instead of their own (textbook SPH, the default). Changes nothing within one
    /// material.
    #[serde(default)]
    pub own_mass_across_materials: bool,
}

impl Default for SphConfig {
    fn default() -> Self {
        Self {
            grad_h: true,
            xsph: 0.0,
            density_sum: DensitySum::Scatter,
            smoothing: SmoothingConfig::default(),
            pair_cache: true,
            own_mass_across_materials: false,
        }
    }
}

/// Smallest number of particles per rayon task of the per-particle time-step vote (the pair
/// passes use the engine's fixed chunks instead).
const BLOCK: usize = 128;

/// Classic SPH over kernel `K` and viscosity `Q`, monomorphised so the physics inlines into
/// the pair loop.
#[derive(Debug, Clone)]
pub struct ClassicSph<const D: usize, K, Q> {
    kernel: K,
    viscosity: Q,
    /// What the time-step vote needs (n_perh, the viscosity's stiffness).
    limits: crate::sph::StepLimits,
    config: SphConfig,
    ideal_h: IdealH,
    /// Grad-h factors Ω (real and ghost particles).
    omega: Vec<f64>,
    /// The viscosity's lagged velocity gradient and Balsara factors (spec §2.2: the previous
    /// evaluation's gradient, promoted at the start of `evaluate`, so that `compatible_dudt`
    /// sees exactly what `evaluate` saw) with their undo buffers ([`Lagged`]).
    lagged: Lagged<D>,
    /// Per-particle factors of the current pass (real and ghost): 1/h and P/(Ω ρ²).
    scratch: Fields,
    /// True while `scratch` holds the factors of the last evaluation (cleared by every state
    /// refresh, restore and particle change), so the compatible pass can reuse them.
    scratch_is_eval: bool,
    /// The pair scalars s_ij (Δ_ij = s_ij r_ij) of the last evaluation, for the compatible
    /// energy pass; see [`PairCache`].
    cache: PairCache,
    /// Real particles per chunk of the symmetric passes; 0 (the default) for
    /// [`crate::engine::sym_chunk`] of the real particles (tests set small ones, to put many
    /// pairs across chunks).
    chunk: usize,
}

/// Per-particle factors the pair loops read, computed once per pass instead of once per pair:
/// a pair then needs multiplications only, and the same expression serves i and j, so pair
/// terms stay exactly antisymmetric.
#[derive(Debug, Clone, Default)]
struct Fields {
    /// 1/h.
    inv_h: Vec<f64>,
    /// P/(Ω ρ²), the pressure coefficient of the momentum equation (spec §3.1).
    p_coef: Vec<f64>,
}

impl Fields {
    fn refresh_inv_h(&mut self, h: &[f64]) {
        self.inv_h.resize(h.len(), 0.0);
        par_fill(&mut self.inv_h, |i| 1.0 / h[i]);
    }

    fn refresh_p_coef(&mut self, pressure: &[f64], omega: &[f64], rho: &[f64]) {
        self.p_coef.resize(rho.len(), 0.0);
        par_fill(&mut self.p_coef, |i| {
            pressure[i] / (omega[i] * rho[i] * rho[i])
        });
    }
}

/// The pair scalars s_ij of the last evaluation, so that the compatible-energy pass uses
/// *bitwise* the pair accelerations of that evaluation (Owen 2014) without recomputing the
/// kernel, the viscosity and its limiter for every pair a second time.
///
/// One vector per chunk of the symmetric passes, holding s_ij for every pair within support
/// (|r_ij| < max(R_i, R_j)) in visiting order ([`PairGeometry::for_each_near_sym`]: a pair
/// inside the chunk once, from its lower index). The rows are sorted
/// ascending after every neighbour build, so which pairs are within support and in which order
/// depends only on the positions and smoothing lengths, not on when the (skin) table was
/// built. The formulation contract (the compatible pass runs at the evaluation's positions)
/// therefore makes the cache valid until the next evaluation; it is dropped on restore and when
/// particles are added or removed, and a block whose pair count does not match is recomputed
/// (giving the same bits, since the recomputation is the very function `evaluate` used).
#[derive(Debug, Clone, Default)]
struct PairCache {
    /// (all particles, real particles) at the evaluation; `None` when empty.
    shape: Option<(usize, usize)>,
    blocks: Vec<Vec<f64>>,
}

impl PairCache {
    fn clear(&mut self) {
        self.shape = None;
    }

    /// Bytes held (capacities).
    fn bytes(&self) -> usize {
        self.blocks.iter().map(|b| b.capacity() * 8).sum::<usize>()
            + self.blocks.capacity() * std::mem::size_of::<Vec<f64>>()
    }
}

/// Read-only per-particle inputs of a pair term.
struct PairInputs<'a, const D: usize> {
    vel: &'a [Vector<D>],
    h: &'a [f64],
    inv_h: &'a [f64],
    rho: &'a [f64],
    c: &'a [f64],
    p_coef: &'a [f64],
    balsara: &'a [f64],
    grad_v: &'a [Tensor<D>],
}

/// What one side k of a pair (i, j) contributes to its own sums.
#[derive(Clone, Copy)]
struct Side {
    /// ∇W_k = g_k r_kl (the kernel gradient with h_k, seen from k).
    g: f64,
    /// P_k/(Ω_k ρ_k²) + ½Π_k.
    coef: f64,
    /// Viscous pressure Q_k = Π_k ρ_k² (time-step vote).
    q: f64,
    /// W(|r_ij|, h_k).
    w: f64,
    /// w'(q_k).
    dwdq: f64,
}

/// Everything one pair contributes, to both sides.
struct PairTerms<const D: usize> {
    /// Δ_ij = s r_ij with Δ_ij = (P_i/(Ω_i ρ_i²) + ½Π_i) ∇W_i + (P_j/(Ω_j ρ_j²) + ½Π_j) ∇W_j
    /// (spec §3.1). Seen from j, s is bitwise the same and r_ij changes sign, so Δ_ji = −Δ_ij.
    s: f64,
    /// v_i − v_j.
    v_ij: Vector<D>,
    /// i's side and j's side. `pair_terms(j, i)` would give them swapped, with the same bits.
    i: Side,
    j: Side,
}

/// Mutable views of one block of the evaluation's outputs.
struct OutBlock<'a, const D: usize> {
    dvdt: &'a mut [Vector<D>],
    dudt: &'a mut [f64],
    drhodt: &'a mut [f64],
    dxdt: &'a mut [Vector<D>],
    div_v: &'a mut [f64],
    grad_v: &'a mut [Tensor<D>],
    h_ideal: &'a mut [f64],
    max_q: &'a mut [f64],
    max_vij: &'a mut [f64],
}

/// Split `s` into its first `n` entries and the rest, leaving `s` as the rest.
fn take_front<'a, T>(s: &mut &'a mut [T], n: usize) -> &'a mut [T] {
    let (a, b) = std::mem::take(s).split_at_mut(n);
    *s = b;
    a
}

/// Split the outputs and the velocity gradient (the formulation's copy, one per real
/// particle) into blocks of `block` particles.
fn out_blocks<'a, const D: usize>(
    out: &'a mut Derivatives<D>,
    grad_v: &'a mut [Tensor<D>],
    block: usize,
) -> Vec<OutBlock<'a, D>> {
    let n = out.len();
    let mut dvdt = &mut out.dvdt[..];
    let mut dudt = &mut out.dudt[..];
    let mut drhodt = &mut out.drhodt[..];
    let mut dxdt = &mut out.dxdt[..];
    let mut div_v = &mut out.div_v[..];
    let mut grad_v = grad_v;
    let mut h_ideal = &mut out.h_ideal[..];
    let mut max_q = &mut out.max_q[..];
    let mut max_vij = &mut out.max_vij[..];
    let mut blocks = Vec::with_capacity(n.div_ceil(block));
    let mut start = 0;
    while start < n {
        let len = block.min(n - start);
        blocks.push(OutBlock {
            dvdt: take_front(&mut dvdt, len),
            dudt: take_front(&mut dudt, len),
            drhodt: take_front(&mut drhodt, len),
            dxdt: take_front(&mut dxdt, len),
            div_v: take_front(&mut div_v, len),
            grad_v: take_front(&mut grad_v, len),
            h_ideal: take_front(&mut h_ideal, len),
            max_q: take_front(&mut max_q, len),
            max_vij: take_front(&mut max_vij, len),
        });
        start += len;
    }
    blocks
}

impl<const D: usize, K: Kernel<D>, Q: ArtificialViscosity<D>> ClassicSph<D, K, Q>
where
    Dim<D>: Dimension<D>,
{
    /// A classic-SPH formulation.
    pub fn new(kernel: K, viscosity: Q, config: SphConfig) -> Self {
        let ideal_h = IdealH::new::<K, D>(&kernel, config.smoothing);
        let limits = crate::sph::StepLimits::new(&kernel, &viscosity, config.smoothing.n_per_h);
        Self {
            kernel,
            viscosity,
            limits,
            config,
            ideal_h,
            omega: Vec::new(),
            lagged: Lagged::default(),
            scratch: Fields::default(),
            scratch_is_eval: false,
            cache: PairCache::default(),
            chunk: 0,
        }
    }

    /// Forget what the last evaluation left for the compatible pass (its pair cache and
    /// per-pass factors), as a restore does.
    fn drop_evaluation(&mut self) {
        self.cache.clear();
        self.scratch_is_eval = false;
    }

    /// The options.
    pub fn config(&self) -> &SphConfig {
        &self.config
    }

    /// Grad-h factors of the last `update_aux`.
    pub fn omega(&self) -> &[f64] {
        &self.omega
    }

    /// Heap bytes held by the formulation's per-particle arrays (capacities): Ω, the lagged
    /// and next velocity gradients, the Balsara factors, the per-pass factors and the pair
    /// cache of the compatible-energy pass.
    pub fn memory_bytes(&self) -> usize {
        8 * (self.omega.capacity() + self.scratch.inv_h.capacity() + self.scratch.p_coef.capacity())
            + self.lagged.bytes()
            + self.cache.bytes()
    }

    /// Real particles per chunk of the symmetric passes over `n_real` real particles.
    fn chunk(&self, n_real: usize) -> usize {
        crate::engine::chunk_or_auto(self.chunk, n_real)
    }

    fn geometry<'a>(&'a self, sys: &HydroSystem<'a, D>) -> PairGeometry<'a, D, K> {
        PairGeometry::of(sys, &self.kernel)
    }

    /// The pair term of (i, j), both sides (spec §3.1). Written so that `pair_terms(j, i)`
    /// gives every symmetric quantity (s, the kernel factors, the viscosity) with the same
    /// bits and the two sides swapped.
    #[inline(always)]
    fn pair_terms(
        &self,
        f: &PairInputs<'_, D>,
        i: usize,
        j: usize,
        r_ij: &Vector<D>,
        r2: f64,
    ) -> PairTerms<D> {
        let r = r2.sqrt();
        let inv_r = 1.0 / r;
        let (w_i, dwdq_i, g_i) = kernel_side::<D, K>(&self.kernel, r, inv_r, f.inv_h[i]);
        let (w_j, dwdq_j, g_j) = kernel_side::<D, K>(&self.kernel, r, inv_r, f.inv_h[j]);
        let v_ij = f.vel[i] - f.vel[j];
        let visc = self.viscosity(f, i, j, r_ij, &v_ij);
        let coef_i = f.p_coef[i] + 0.5 * visc.pi_i;
        let coef_j = f.p_coef[j] + 0.5 * visc.pi_j;
        PairTerms {
            s: g_i * coef_i + g_j * coef_j,
            v_ij,
            i: Side {
                g: g_i,
                coef: coef_i,
                q: visc.pi_i * f.rho[i] * f.rho[i],
                w: w_i,
                dwdq: dwdq_i,
            },
            j: Side {
                g: g_j,
                coef: coef_j,
                q: visc.pi_j * f.rho[j] * f.rho[j],
                w: w_j,
                dwdq: dwdq_j,
            },
        }
    }

    /// The viscous terms of the pair (i, j) (spec §2).
    #[inline(always)]
    fn viscosity(
        &self,
        f: &PairInputs<'_, D>,
        i: usize,
        j: usize,
        r_ij: &Vector<D>,
        v_ij: &Vector<D>,
    ) -> ViscousTerms {
        self.viscosity.pair(&ViscosityPair {
            r_ij: *r_ij,
            v_ij: *v_ij,
            h_i: f.h[i],
            h_j: f.h[j],
            rho_i: f.rho[i],
            rho_j: f.rho[j],
            c_i: f.c[i],
            c_j: f.c[j],
            balsara_i: f.balsara[i],
            balsara_j: f.balsara[j],
            grad_v_i: &f.grad_v[i],
            grad_v_j: &f.grad_v[j],
        })
    }

    /// The pair inputs over the given per-pass factors.
    fn inputs<'a>(
        &'a self,
        sys: &HydroSystem<'a, D>,
        thermo: &'a Thermo,
        fields: &'a Fields,
    ) -> PairInputs<'a, D> {
        let part = sys.particles;
        PairInputs {
            vel: part.vel(),
            h: part.h(),
            inv_h: &fields.inv_h,
            rho: part.rho(),
            c: &thermo.sound_speed,
            p_coef: &fields.p_coef,
            balsara: &self.lagged.balsara,
            grad_v: &self.lagged.lag,
        }
    }

    /// Make the previous evaluation's velocity gradient the viscosity's copy (spec §2.2: the
    /// AV lags the hydro by one evaluation) and compute the Balsara factors from it. Done at
    /// the start of `evaluate`, so every later pass until the next evaluation (the compatible
    /// energy passes) sees exactly the fields this evaluation used, however often the
    /// integrator refreshes the derived fields in between.
    fn promote_velocity_gradient(&mut self, sys: &HydroSystem<'_, D>, thermo: &Thermo) {
        self.lagged
            .promote(sys, &self.viscosity, &thermo.sound_speed);
    }

    /// One side's sums of a force-loop pair, seen from `me` with neighbour `ot` (r = r_me −
    /// r_ot, v = v_me − v_ot, `t` me's side of the pair, `w_ot` W with the other side's h): the
    /// same expression serves i and j, so a pair visited once gives j exactly the bits j's own
    /// visit would (engine::PairGeometry::for_each_near_sym). A method, not a closure, so that
    /// both calls are inlined (the closure was left out of line).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn side_sums(
        &self,
        sys: &HydroSystem<'_, D>,
        acc: &mut Acc<D>,
        me: usize,
        ot: usize,
        r: &Vector<D>,
        v: &Vector<D>,
        s: f64,
        t: &Side,
        w_ot: f64,
    ) {
        let part = sys.particles;
        let (mass, rho, mat) = (part.mass(), part.rho(), part.material());
        let xsph = self.config.xsph;
        let m_ot = mass[ot];
        acc.dv -= r * (m_ot * s);
        // du_i = Σ m_j (P_i/(Ω_i ρ_i²) + ½Π_i) v_ij·∇W_i (spec §3.1).
        acc.du += m_ot * t.coef * (t.g * v.dot(r));
        // Linearly corrected gradient pieces: A = −Σ m_j v_ij ⊗ ∇W_i,
        // M = −Σ m_j r_ij ⊗ ∇W_i (spec §3.1, continuity).
        let mg = m_ot * t.g;
        acc.a -= (v * r.transpose()) * mg;
        acc.m -= (r * r.transpose()) * mg;
        if t.w > 0.0 {
            acc.n_nb += 1;
        }
        // Ideal-h moment, f_ij = 1 within a material, volume ratio across (§5.3).
        let fm = if mat[me] == mat[ot] {
            1.0
        } else {
            m_ot * rho[me] / (mass[me] * rho[ot])
        };
        acc.moment += fm * t.dwdq.abs();
        acc.max_q = acc.max_q.max(t.q);
        acc.max_vij = acc.max_vij.max(v.norm_squared());
        if xsph != 0.0 {
            let w = 0.5 * (mass[me] / rho[me] * t.w + m_ot / rho[ot] * w_ot);
            acc.xsph += v * w;
            acc.xsph_w += w;
        }
    }

    /// The compatible du/dt of the real particles of one chunk (particles `i0..i0 +
    /// out.len()`), with the pair scalars `s(i, j, r_ij, r²)` asked for in the evaluation's
    /// visiting order ([`PairGeometry::for_each_near_sym`]).
    #[inline(always)]
    fn compatible_block(
        geo: &PairGeometry<'_, D, K>,
        mass: &[f64],
        v_half: &[Vector<D>],
        dudt0: &[f64],
        i0: usize,
        out: &mut [f64],
        mut s: impl FnMut(usize, usize, &Vector<D>, f64) -> f64,
    ) {
        out.fill(0.0);
        let end = i0 + out.len();
        // A_ij = −m_j Δ_ij = −m_j s_ij r_ij: the acceleration of i due to j. The pair's work
        // on i is (v_j^½ − v_i^½)·A_ij; j's view of the same pair gives m_i/m_j times it, so
        // the shares w and 1 − w conserve m_i du_ij in total. One expression for both sides
        // (r_ji = −r_ij bitwise), so a pair visited once gives j the bits of j's own visit.
        let side = |me: usize, ot: usize, r: &Vector<D>, s: f64| {
            let a = r * (-mass[ot] * s);
            let du = (v_half[ot] - v_half[me]).dot(&a);
            owen_weight(dudt0[me], dudt0[ot], du) * du
        };
        for i in i0..end {
            // i's own row sums in a register, added once to what earlier rows gave it (a
            // running total in memory would put a store-to-load dependency on every pair).
            let mut du_i = 0.0;
            geo.for_each_near_sym(i, i0, end, |j, r_ij, r2, both| {
                let s = s(i, j, r_ij, r2);
                du_i += side(i, j, r_ij, s);
                if both {
                    out[j - i0] += side(j, i, &-r_ij, s);
                }
            });
            out[i - i0] += du_i;
        }
    }
}

/// Per-particle accumulator of the force loop.
#[derive(Clone, Copy)]
struct Acc<const D: usize> {
    dv: Vector<D>,
    du: f64,
    a: Tensor<D>,
    m: Tensor<D>,
    n_nb: usize,
    moment: f64,
    max_q: f64,
    max_vij: f64,
    xsph: Vector<D>,
    xsph_w: f64,
}

impl<const D: usize, K: Kernel<D>, Q: ArtificialViscosity<D>> Formulation<D> for ClassicSph<D, K, Q>
where
    Dim<D>: Dimension<D>,
{
    fn name(&self) -> &'static str {
        "sph"
    }

    fn memory_bytes(&self) -> usize {
        ClassicSph::memory_bytes(self)
    }

    fn kernel_extent(&self) -> f64 {
        self.kernel.extent()
    }

    /// Summation density ρ_i = m_i W(0, h_i) + Σ_j m_j W(r_ij, h) for materials with summation
    /// density, with h = h_j (scatter, the reference code's choice, default) or h = h_i
    /// (gather, the textbook form); see [`DensitySum`].
    fn pre_step(&mut self, sys: &HydroSystem<'_, D>, rho: &mut [f64]) -> Result<(), HydroError> {
        self.scratch_is_eval = false;
        self.scratch.refresh_inv_h(sys.particles.h());
        let geo = self.geometry(sys).with_inv_h(&self.scratch.inv_h);
        // m̂_j: the neighbour's mass, or i's own across materials (spec §3.1).
        crate::fsisph::kinematics::summation_density(
            sys,
            &geo,
            self.config.own_mass_across_materials,
            self.config.density_sum == DensitySum::Scatter,
            self.chunk,
            rho,
        );
        Ok(())
    }

    fn update_aux(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        let n = sys.particles.len();
        self.scratch_is_eval = false;
        thermo.resize(n);
        evaluate_eos(
            sys.particles,
            sys.materials,
            n,
            &mut thermo.pressure,
            &mut thermo.sound_speed,
        )?;
        // Grad-h: Ω_i = −Σ_j q w'(q)/h^D / (D n_i), n_i = Σ_j W_ij + W(0,h_i) (number-density
        // form, spec §3.1); 1 if the particle has no neighbour within its own support. The
        // common factor 1/h_i^D of both sums cancels and is left out.
        self.omega.resize(n, 1.0);
        if self.config.grad_h {
            self.scratch.refresh_inv_h(sys.particles.h());
            let geo = PairGeometry::of(sys, &self.kernel).with_inv_h(&self.scratch.inv_h);
            let w0 = self.kernel.w(0.0);
            let n_real = sys.n_real;
            let h = sys.particles.h();
            // (Σ_j W(r_ij, h_i), Σ_j q_i w'(q_i)) in a symmetric pass; beyond i's support
            // both terms are exactly 0, so pairs within j's support only add nothing.
            let sums = pair_sums(&geo, self.chunk, (n, n_real), (0.0, 0.0), |acc, _, p| {
                acc.0 += p.w_i;
                acc.1 += p.q_i * p.dwdq_i;
            });
            self.omega[..n_real]
                .par_iter_mut()
                .zip(sums)
                .enumerate()
                .for_each(|(i, (om, (wsum, dsum)))| {
                    // n_i h_i^D = W(0) + h_i^D Σ W_ij: the common 1/h_i^D cancels.
                    let nsum = w0 + pow_d::<D>(h[i]) * wsum;
                    *om = if dsum < 0.0 {
                        (-dsum / (D as f64 * nsum)).max(1e-30)
                    } else {
                        1.0
                    };
                });
            sys.ghosts.copy_scalar(n_real, &mut self.omega);
        } else {
            self.omega.iter_mut().for_each(|o| *o = 1.0);
        }
        // Keep the viscosity's lagged fields sized to the current particles, ghosts as copies
        // of their owners (idempotent: real entries are untouched), so a compatible pass that
        // runs before the next evaluation can read every particle.
        self.lagged.fit(sys);
        Ok(())
    }

    fn update_thermo(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        let n = sys.particles.len();
        self.scratch_is_eval = false;
        thermo.resize(n);
        evaluate_eos(
            sys.particles,
            sys.materials,
            n,
            &mut thermo.pressure,
            &mut thermo.sound_speed,
        )
    }

    fn evaluate(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        out: &mut Derivatives<D>,
    ) -> Result<(), HydroError> {
        let n_real = sys.n_real;
        let n = sys.particles.len();
        if out.len() != n_real {
            *out = Derivatives::zeros(n_real);
        }
        self.promote_velocity_gradient(sys, thermo);
        let part = sys.particles;
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.refresh_inv_h(part.h());
        self.omega.resize(n, 1.0);
        scratch.refresh_p_coef(&thermo.pressure, &self.omega, part.rho());
        let use_cache = self.config.pair_cache;
        let mut cache = std::mem::take(&mut self.cache);
        if use_cache {
            cache
                .blocks
                .resize_with(n_real.div_ceil(self.chunk(n_real)), Vec::new);
        } else {
            cache.blocks = Vec::new();
        }
        let mut no_pairs: Vec<Vec<f64>> = Vec::new();
        no_pairs.resize_with(
            if use_cache {
                0
            } else {
                n_real.div_ceil(self.chunk(n_real))
            },
            Vec::new,
        );
        let pair_store = if use_cache {
            &mut cache.blocks
        } else {
            &mut no_pairs
        };
        // The velocity gradient goes straight into the copy the next evaluation promotes.
        let mut grad_v = std::mem::take(&mut self.lagged.next);
        grad_v.clear();
        grad_v.resize(n_real, Tensor::<D>::zeros());
        let this = &*self;
        let geo = this.geometry(sys);
        let f = this.inputs(sys, thermo, &scratch);
        let (mass, rho, vel, h, mat) = (
            part.mass(),
            part.rho(),
            part.vel(),
            part.h(),
            part.material(),
        );
        let xsph = this.config.xsph;
        let ideal = &this.ideal_h;
        let two_d = 1usize << D;
        let zero = Acc::<D> {
            dv: Vector::<D>::zeros(),
            du: 0.0,
            a: Tensor::<D>::zeros(),
            m: Tensor::<D>::zeros(),
            n_nb: 0,
            moment: 0.0,
            max_q: 0.0,
            max_vij: 0.0,
            xsph: Vector::<D>::zeros(),
            xsph_w: 0.0,
        };
        let chunk = self.chunk(n_real);
        // Accumulators for one chunk at a time per rayon job (not one per particle).
        out_blocks(out, &mut grad_v, chunk)
            .into_par_iter()
            .zip(pair_store.par_iter_mut())
            .enumerate()
            .for_each_init(Vec::<Acc<D>>::new, |acc, (b, (o, pairs))| {
                pairs.clear();
                let (lo, len) = (b * chunk, o.dvdt.len());
                acc.clear();
                acc.resize(len, zero);
                for i in lo..lo + len {
                    geo.for_each_near_sym(i, lo, lo + len, |j, r_ij, r2, both| {
                        let t = this.pair_terms(&f, i, j, r_ij, r2);
                        // The compatible pass reuses exactly this s, in this order.
                        if use_cache {
                            pairs.push(t.s);
                        }
                        this.side_sums(
                            sys,
                            &mut acc[i - lo],
                            i,
                            j,
                            r_ij,
                            &t.v_ij,
                            t.s,
                            &t.i,
                            t.j.w,
                        );
                        if both {
                            this.side_sums(
                                sys,
                                &mut acc[j - lo],
                                j,
                                i,
                                &-r_ij,
                                &-t.v_ij,
                                t.s,
                                &t.j,
                                t.i.w,
                            );
                        }
                    });
                }
                if use_cache {
                    crate::engine::trim_slack(pairs);
                }
                for (k, acc) in acc.iter().enumerate() {
                    let i = lo + k;
                    o.dvdt[k] = acc.dv;
                    o.dudt[k] = acc.du;
                    let corrected =
                        if acc.n_nb > two_d && Dim::<D>::determinant(&acc.m).abs() > 1e-10 {
                            Dim::<D>::inverse(&acc.m).map(|minv| acc.a * minv)
                        } else {
                            None
                        };
                    let g = corrected.unwrap_or(acc.a / rho[i]);
                    o.drhodt[k] = -rho[i] * g.trace();
                    o.div_v[k] = g.trace();
                    o.grad_v[k] = g;
                    let z = match D {
                        1 => acc.moment,
                        2 => acc.moment.sqrt(),
                        _ => acc.moment.cbrt(),
                    };
                    o.h_ideal[k] = ideal.relax(h[i], z);
                    o.max_q[k] = acc.max_q;
                    o.max_vij[k] = acc.max_vij.sqrt();
                    o.dxdt[k] = if xsph != 0.0 {
                        let self_w = mass[i] / rho[i] * geo.self_weight(i);
                        vel[i] - acc.xsph * (xsph / (acc.xsph_w + self_w))
                    } else {
                        vel[i]
                    };
                }
            });
        cache.shape = use_cache.then_some((n, n_real));
        self.cache = cache;
        self.scratch = scratch;
        self.scratch_is_eval = true;
        self.lagged.next = grad_v;
        crate::material::check_finite(part, sys.materials, "du/dt", &out.dudt)?;
        if let Some(i) = out
            .dvdt
            .iter()
            .position(|a| !a.iter().all(|x| x.is_finite()))
        {
            return Err(HydroError::NonFinite {
                field: "dv/dt",
                index: i,
                id: part.id()[i],
                material: sys.materials.name(mat[i]).unwrap_or("?").to_string(),
                value: out.dvdt[i]
                    .iter()
                    .copied()
                    .find(|x| !x.is_finite())
                    .unwrap_or(f64::NAN),
            });
        }
        Ok(())
    }

    fn compatible_dudt(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        v_half: &[Vector<D>],
        dudt0: &[f64],
        out: &mut [f64],
    ) {
        let geo = self.geometry(sys);
        let mass = sys.particles.mass();
        let n_real = sys.n_real;
        let cached = self.cache.shape == Some((sys.particles.len(), n_real))
            && self.cache.blocks.len() == n_real.div_ceil(self.chunk(n_real));
        // Without the cache (after a restore, or after particles were added or removed)
        // the pair scalars are recomputed with the evaluation's own function from the same
        // state, which gives the same bits.
        let recompute = || {
            let mut fields = Fields::default();
            fields.refresh_inv_h(sys.particles.h());
            fields.refresh_p_coef(&thermo.pressure, &self.omega, sys.particles.rho());
            fields
        };
        // The evaluation's own factors when they are still current, else recomputed.
        let own = self.scratch_is_eval
            && self.scratch.inv_h.len() == sys.particles.len()
            && self.scratch.p_coef.len() == sys.particles.len();
        let local = if cached || own {
            None
        } else {
            Some(recompute())
        };
        let fields = if cached {
            None
        } else {
            Some(local.as_ref().unwrap_or(&self.scratch))
        };
        let chunk_len = self.chunk(n_real);
        out[..n_real]
            .par_chunks_mut(chunk_len)
            .enumerate()
            .for_each(|(b, chunk)| {
                let i0 = b * chunk_len;
                let slow = |chunk: &mut [f64], fields: &Fields| {
                    let f = self.inputs(sys, thermo, fields);
                    Self::compatible_block(&geo, mass, v_half, dudt0, i0, chunk, |i, j, r, r2| {
                        self.pair_terms(&f, i, j, r, r2).s
                    });
                };
                if let Some(fields) = fields {
                    slow(chunk, fields);
                    return;
                }
                let pairs = &self.cache.blocks[b];
                let mut k = 0;
                Self::compatible_block(&geo, mass, v_half, dudt0, i0, chunk, |_, _, _, _| {
                    let s = pairs.get(k).copied().unwrap_or(f64::NAN);
                    k += 1;
                    s
                });
                if k != pairs.len() {
                    // The pairs within support changed since the evaluation (a broken
                    // contract): recompute this block rather than use mismatched scalars.
                    slow(chunk, &recompute());
                }
            });
    }

    fn particles_changed(&mut self, keep: &[bool], added: usize) {
        self.cache.clear();
        self.scratch_is_eval = false;
        // Between steps: nothing to undo, and the spares no longer match the particles.
        self.lagged.disarm();
        // The last evaluation's gradient (per real particle) becomes the viscosity's copy at
        // the next evaluation: keep the survivors' entries, zero for new particles.
        if self.lagged.next.len() == keep.len() {
            let mut k = keep.iter();
            self.lagged.next.retain(|_| *k.next().unwrap_or(&true));
            self.lagged
                .next
                .extend(std::iter::repeat_n(Tensor::<D>::zeros(), added));
        } else {
            self.lagged.next.clear();
        }
        // The current copy and the Balsara factors are rebuilt from it at the next evaluation;
        // until then (a leapfrog kick's compatible pass) the survivors keep theirs.
        let n_old = keep.len();
        if self.lagged.lag.len() >= n_old {
            self.lagged.lag.truncate(n_old);
            let mut k = keep.iter();
            self.lagged.lag.retain(|_| *k.next().unwrap_or(&true));
            self.lagged
                .lag
                .extend(std::iter::repeat_n(Tensor::<D>::zeros(), added));
        }
        if self.lagged.balsara.len() >= n_old {
            self.lagged.balsara.truncate(n_old);
            let mut k = keep.iter();
            self.lagged.balsara.retain(|_| *k.next().unwrap_or(&true));
            self.lagged.balsara.extend(std::iter::repeat_n(1.0, added));
        }
    }

    fn save_state_into(&self, out: &mut Vec<f64>) {
        // Layout: [n_lag, n_next, n_balsara, lag tensors..., next tensors..., balsara...]
        // (tensors column-major). These are the fields the compatible passes after the last
        // evaluation read and that cannot be recomputed from the particles. (The pair cache
        // can: a restored run recomputes it, bitwise.)
        self.lagged.save_into(out);
    }

    fn restore_state(&mut self, data: &[f64]) -> Result<(), HydroError> {
        self.drop_evaluation();
        self.lagged.restore_from(data)
    }

    /// Arms the undo record instead of copying the state: the step's evaluation keeps what
    /// it retires ([`Lagged`]; with [`UndoScope::NextEvaluation`] only what puts the last
    /// gradient back), so `saved` stays empty (72 B per particle less in 2-D than the
    /// integrator's copy; a full-scope step keeps 40 B of spares here, an RK2 step none).
    fn begin_step(&mut self, saved: &mut Vec<f64>, scope: UndoScope) {
        self.lagged.begin_step(saved, scope);
    }

    fn undo_step(&mut self, saved: &[f64]) -> Result<(), HydroError> {
        match self
            .lagged
            .undo("classic SPH undoes one evaluation per step and this step made two")?
        {
            // `begin_step` was not called: `saved` is a full copy.
            Undone::RestoreSaved => self.restore_state(saved),
            Undone::Done => {
                self.drop_evaluation();
                Ok(())
            }
        }
    }

    fn velocity_gradient(&self) -> &[Tensor<D>] {
        &self.lagged.next
    }

    fn dt_vote(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        derivs: &Derivatives<D>,
        cfl: f64,
    ) -> DtVote {
        dt_vote_all(sys, thermo, derivs, &self.limits, cfl)
    }
}

/// What the shared time-step vote needs from a formulation besides the state: ℓ = h/n_perh
/// and the viscosity's stiffness K′ C_l ([`crate::viscous_stiffness`]; 0 for none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimits {
    /// Particles per smoothing length (ℓ = h/n_perh).
    pub n_per_h: f64,
    /// K′ C_l of the viscosity with the formulation's kernel.
    pub visc_k: f64,
}

impl StepLimits {
    /// The limits of a formulation with this kernel, viscosity and n_perh.
    pub fn new<const D: usize, K: Kernel<D>, Q: ArtificialViscosity<D>>(
        kernel: &K,
        viscosity: &Q,
        n_per_h: f64,
    ) -> Self {
        Self {
            n_per_h,
            visc_k: crate::viscous_stiffness(kernel, viscosity),
        }
    }
}

/// The smallest [`particle_dt_vote`] over the real particles, times `cfl`: the time-step vote
/// every formulation shares. `min` is exact in any order, and ties go to the lower index, so
/// the vote does not depend on the thread count.
pub fn dt_vote_all<const D: usize>(
    sys: &HydroSystem<'_, D>,
    thermo: &Thermo,
    derivs: &Derivatives<D>,
    limits: &StepLimits,
    cfl: f64,
) -> DtVote {
    let part = sys.particles;
    let StepLimits { n_per_h, visc_k } = *limits;
    let mut v = (0..sys.n_real)
        .into_par_iter()
        .with_min_len(BLOCK)
        .map(|i| {
            let h = part.h()[i];
            particle_dt_vote(i, h / n_per_h, h, visc_k, thermo, part.rho()[i], derivs)
        })
        .reduce(DtVote::unconstrained, DtVote::min);
    v.dt *= cfl;
    v
}

/// Largest step, in units of the viscous relaxation time h/(K′ C_l c), before the CFL factor:
/// with the default CFL 0.25 the step is at most 0.75 h/(K′ C_l c).
///
/// Measured on planar Noh (1-D, N = 100, limited Monaghan–Gingold; docs/validation.md,
/// "Viscous time-step limit"): without this limit the post-shock state rings once
/// dt K′ C_l c/h exceeds 1.3–3.1 (Wendland C2/C4/C6 at n_per_h 2–4, C_l 2–3; the onset
/// moves with the kernel and n_per_h, the lowest seen was 1.27), so 0.75 keeps a factor
/// ≥ 1.7 from every onset seen. It is inactive wherever K′ C_l / n_per_h < 3, which covers
/// every shipped scene (a test checks) and the trade-off ladder's kernels (the largest,
/// Wendland C6 at n_per_h 4 with C_l 1 in 1-D, is 2.8), so their steps and results are
/// unchanged. It is conservative elsewhere: Wendland C4 at n_per_h 2.5 with C_l 1 (3.6) did
/// not ring without it; there the limit is 0.83× the sound-speed step, and planar Noh took
/// 865 steps against 839 (the pair-velocity vote was nearly as strict already).
pub const VISCOUS_DIFFUSION_NUMBER: f64 = 3.0;

/// The per-particle time-step criteria of spec §4.3 with length ℓ = h/n_perh: sound speed
/// ℓ/c, viscosity ℓ/√(Q_max/ρ), velocity divergence 1/|∇·v|, acceleration √(ℓ/|a|) (the
/// usual Monaghan form; the reference code's 0.1·max(ℓ/|v|, |v|/|a|) is not used) and pair
/// velocity ℓ/max|v_ij|; and, not in the reference code, viscous diffusion
/// [`VISCOUS_DIFFUSION_NUMBER`]·h/(K′ C_l c) with `visc_k` = K′ C_l (skipped when 0).
/// Shared by every formulation.
pub fn particle_dt_vote<const D: usize>(
    i: usize,
    ell: f64,
    h: f64,
    visc_k: f64,
    thermo: &Thermo,
    rho: f64,
    d: &Derivatives<D>,
) -> DtVote {
    let mut best = DtVote::unconstrained();
    let mut vote = |dt: f64, reason: &'static str| {
        if dt < best.dt {
            best = DtVote {
                dt,
                particle: i,
                reason,
            };
        }
    };
    let c = thermo.sound_speed[i].max(1e-300);
    vote(ell / c, "sound speed");
    if visc_k > 0.0 {
        vote(
            VISCOUS_DIFFUSION_NUMBER * h / (visc_k * c),
            "viscous diffusion",
        );
    }
    if d.max_q[i] > 0.0 {
        vote(ell / (d.max_q[i] / rho).sqrt(), "viscosity");
    }
    let div = d.div_v[i].abs();
    if div > 0.0 {
        vote(1.0 / div, "divergence");
    }
    let a = d.dvdt[i].norm();
    if a > 0.0 {
        vote((ell / a).sqrt(), "acceleration");
    }
    if d.max_vij[i] > 0.0 {
        vote(ell / d.max_vij[i], "pair velocity");
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::test_scene::{
        Built, Passes, check_against_gather, check_next_evaluation_undo, passes, viscosity,
    };
    use sph_kernels::KernelKind;

    fn run(b: &Built, chunk: usize, cache: bool) -> Passes {
        let config = SphConfig {
            xsph: 0.5,
            pair_cache: cache,
            ..SphConfig::default()
        };
        let mut f = ClassicSph::new(KernelKind::WendlandC4, viscosity(), config);
        if chunk > 0 {
            f.chunk = chunk;
        }
        passes(b, &mut f)
    }

    /// With chunks of one particle every pair is visited from both ends, one side each: the
    /// gather loop every formulation started from. Larger chunks visit pairs inside a chunk
    /// once and give j its side from i's visit; both must agree (tolerances in
    /// `assert_matches`). XSPH is on so that its sums are checked too.
    #[test]
    fn symmetric_passes_equal_the_gather() {
        let b = Built::new();
        check_against_gather("sph", |chunk, cache| run(&b, chunk, cache));
    }

    /// `undo_step` after one evaluation puts back exactly the state `begin_step` saw (the
    /// state as `save_state` writes it, bit for bit, on the test scene with its wall ghosts);
    /// after two evaluations in one step, which the buffer swap cannot undo, it says so
    /// instead of leaving a wrong state.
    #[test]
    fn a_step_is_undone_to_the_bit_or_refused() {
        let b = Built::new();
        let sys = b.sys();
        let config = SphConfig {
            pair_cache: true,
            ..SphConfig::default()
        };
        let mut f = ClassicSph::new(KernelKind::WendlandC4, viscosity(), config);
        let _ = passes(&b, &mut f);
        let before = f.save_state();
        let mut thermo = Thermo::default();
        let mut out = Derivatives::zeros(b.n_real);
        // The step's state: other velocities, so its gradient differs.
        let mut moved = Built::new();
        moved.p.vel_mut().iter_mut().for_each(|v| *v *= -1.5);
        let sys_moved = moved.sys();
        let mut saved = vec![1.0; 3];
        f.begin_step(&mut saved, UndoScope::Full);
        assert!(saved.is_empty(), "classic SPH keeps no copy");
        f.update_aux(&sys_moved, &mut thermo).unwrap();
        f.evaluate(&sys_moved, &thermo, &mut out).unwrap();
        assert!(
            f.save_state() != before,
            "the evaluation changed the lagged fields"
        );
        f.undo_step(&saved).unwrap();
        let after = f.save_state();
        assert_eq!(after.len(), before.len());
        assert!(
            after
                .iter()
                .zip(&before)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "the undone state differs from the state at the step's start"
        );
        f.begin_step(&mut saved, UndoScope::Full);
        f.evaluate(&sys, &thermo, &mut out).unwrap();
        f.evaluate(&sys, &thermo, &mut out).unwrap();
        assert!(matches!(f.undo_step(&saved), Err(HydroError::Undo { .. })));
    }

    /// Under `UndoScope::NextEvaluation` (RK2) an undone step keeps no copy and leaves the
    /// next evaluation exactly as if it had not been tried (`check_next_evaluation_undo`),
    /// also when the undone evaluation had nothing to promote (the first one); and it keeps
    /// no spare buffers.
    #[test]
    fn a_next_evaluation_undo_gives_the_next_evaluation_its_bits() {
        let make = || ClassicSph::new(KernelKind::WendlandC4, viscosity(), SphConfig::default());
        check_next_evaluation_undo("sph", make, &[0, 1, 2]);
        let b = Built::new();
        let sys = b.sys();
        let mut f = make();
        let mut thermo = Thermo::default();
        let mut out = Derivatives::zeros(b.n_real);
        for _ in 0..2 {
            let mut saved = Vec::new();
            f.begin_step(&mut saved, UndoScope::NextEvaluation);
            f.update_aux(&sys, &mut thermo).unwrap();
            f.evaluate(&sys, &thermo, &mut out).unwrap();
        }
        f.undo_step(&[]).unwrap();
        assert!(f.lagged.bytes() > 0);
        assert!(!f.lagged.holds_spares(), "an RK2 step keeps no spares");
    }
}

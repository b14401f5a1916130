//! Pressure–energy SPH (PSPH, Hopkins 2013; spec §3.2).
//!
//! The pressure is not evaluated from the equation of state but smoothed directly:
//! P̄_i = Σ_j (γ_j − 1) m_j u_j W(r_ij, h_i) + (γ_i − 1) m_i u_i W(0, h_i). The momentum
//! equation uses P̄ with the h-correction factors f_ij = 1 − F_i/(m_j u_j) of spec §3.2, the
//! energy equation is the matching consistent form, and the compatible update (Owen 2014) is
//! the same as classic SPH. Only gamma-law materials are accepted: P̄ is a sum of (γ − 1) m u,
//! which is the pressure only for P = (γ − 1) ρ u ([`HydroError::UnsupportedMaterial`]
//! otherwise).
//!
//! Continuity, the velocity gradient, the ideal-h update and the time-step vote are shared
//! with classic SPH ([`crate::fsisph::kinematics`]).

use crate::engine::{Pair, PairCache, PairGeometry, pair_sums, pow_d};
use crate::error::HydroError;
use crate::formulation::{
    Derivatives, DtVote, Formulation, HydroSystem, Thermo, UndoScope, owen_weight,
};
use crate::fsisph::kinematics::{
    KinAcc, finish_kinematics, restore_tensors, save_tensors, summation_density,
};
use crate::lagged::{Lagged, Undone};
use crate::smoothing::{IdealH, SmoothingConfig};
use crate::sph::{DensitySum, dt_vote_all};
use crate::viscosity::{ArtificialViscosity, ViscosityPair};
use rayon::prelude::*;
use sph_core::{Dim, Dimension, Tensor, Vector};
use sph_kernels::Kernel;

/// Options of PSPH.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PsphConfig {
    /// Smoothing-length update settings (n_perh also sets the time-step length scale).
    pub smoothing: SmoothingConfig,
    /// Form of the summation density (default: the reference code's scatter form, spec §3.2
    /// "same scatter form as SPH"). PSPH's forces do not use ρ, but its viscosity, velocity
    /// gradient and ideal h do: at N = 100 the planar-Noh L1(ρ) (quintic spline, n_perh 1.35)
    /// is 0.0616 with the scatter form and 0.0752 with the gather form, against the reference
    /// code's 0.0607.
    #[serde(default)]
    pub density_sum: DensitySum,
    /// Keep each pair's Δ_ij (D numbers) from the evaluation for the compatible-energy pass
    /// instead of recomputing the pair there: bitwise the same result, 15–24 % less time per
    /// RK2 step (2-D 256², 3-D 32³; docs/performance.md), for D·8 bytes per computed pair (a
    /// pair inside a symmetric-pass chunk once): +0.45 KB per particle in 2-D, +1.3 KB in
    /// 3-D. On by default since 2026-12-19; `false` for runs that must fit in less memory.
    #[serde(default = "default_true")]
    pub pair_cache: bool,
}

fn default_true() -> bool {
    true
}

impl Default for PsphConfig {
    fn default() -> Self {
        Self {
            smoothing: SmoothingConfig::default(),
            density_sum: DensitySum::default(),
            pair_cache: true,
        }
    }
}

/// PSPH over kernel `K` and viscosity `Q`.
#[derive(Debug, Clone)]
pub struct Psph<const D: usize, K, Q> {
    kernel: K,
    viscosity: Q,
    /// What the time-step vote needs (n_perh, the viscosity's stiffness).
    limits: crate::sph::StepLimits,
    config: PsphConfig,
    ideal_h: IdealH,
    /// γ − 1 per material index.
    gm1: Vec<f64>,
    /// Smoothed pressure P̄ (real and ghost particles).
    p_bar: Vec<f64>,
    /// Correction F_i of spec §3.2 (f_ij = 1 − F_i/(m_j u_j)).
    corr: Vec<f64>,
    /// 1/P̄ (0 where P̄ ≤ 0) and 1/(m u) (0 where u ≤ 0), per particle, from the same
    /// `update_aux`: the pair terms then multiply instead of dividing four times per pair
    /// (each pair is visited from both ends, in the force loop and the compatible pass).
    inv_p_bar: Vec<f64>,
    inv_mu: Vec<f64>,
    /// The viscosity's lagged velocity gradient and Balsara factors (spec §2.2), with the
    /// undo buffers that spare the integrator a state copy per step ([`Lagged`]).
    lagged: Lagged<D>,
    /// The evaluation's Δ_ij per pair ([`PsphConfig::pair_cache`]).
    cache: PairCache,
    /// 1/h per particle for the pair loops (scratch, not state).
    inv_h: Vec<f64>,
}

struct Terms<const D: usize> {
    delta: Vector<D>,
    /// i's energy coefficient: (γ_i−1)(γ_j−1)u_i u_j f_ij/P̄_i + ½Π_i.
    coef_i: f64,
    /// j's: the bits `terms` gives as `coef_i` seen from j.
    coef_j: f64,
    v_ij: Vector<D>,
    /// Viscous pressures Π_k ρ_k² of i and j (time-step vote).
    q_i: f64,
    q_j: f64,
}

impl<const D: usize, K: Kernel<D>, Q: ArtificialViscosity<D>> Psph<D, K, Q>
where
    Dim<D>: Dimension<D>,
{
    /// A PSPH formulation.
    pub fn new(kernel: K, viscosity: Q, config: PsphConfig) -> Self {
        let ideal_h = IdealH::new::<K, D>(&kernel, config.smoothing);
        let limits = crate::sph::StepLimits::new(&kernel, &viscosity, config.smoothing.n_per_h);
        Self {
            kernel,
            viscosity,
            limits,
            config,
            ideal_h,
            gm1: Vec::new(),
            p_bar: Vec::new(),
            corr: Vec::new(),
            inv_p_bar: Vec::new(),
            inv_mu: Vec::new(),
            lagged: Lagged::default(),
            cache: PairCache::default(),
            inv_h: Vec::new(),
        }
    }

    /// Heap bytes of the pair cache and the number of compatible-pass blocks so far that
    /// recomputed their pairs instead of reading it.
    pub fn pair_cache_stats(&self) -> (usize, usize) {
        (self.cache.bytes(), self.cache.recomputed_blocks())
    }

    /// The options.
    pub fn config(&self) -> &PsphConfig {
        &self.config
    }

    /// The smoothed pressure P̄ of the last `update_aux`.
    pub fn smoothed_pressure(&self) -> &[f64] {
        &self.p_bar
    }

    /// Pressure-energy volume (γ − 1) m u / P̄ of particle k.
    #[inline(always)]
    fn volume(&self, sys: &HydroSystem<'_, D>, k: usize) -> f64 {
        let part = sys.particles;
        self.gm1[part.material()[k].index()] * part.mass()[k] * part.u()[k] / self.p_bar[k]
    }

    /// γ − 1 of every material (an error for a non-gamma-law one) and `thermo` sized to the
    /// particles, real and ghost, whose count it returns.
    fn refresh_gammas(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<usize, HydroError> {
        self.gm1 = Self::gammas(sys)?;
        thermo.resize(sys.particles.len());
        Ok(sys.particles.len())
    }

    /// c ← √(γ(γ−1)u) of real and ghost particles (spec §3.2), from `gm1`.
    fn sound_speeds(&self, sys: &HydroSystem<'_, D>, thermo: &mut Thermo) {
        let (u, mat) = (sys.particles.u(), sys.particles.material());
        for (i, c) in thermo.sound_speed[..sys.particles.len()]
            .iter_mut()
            .enumerate()
        {
            let g = self.gm1[mat[i].index()];
            *c = ((g + 1.0) * g * u[i].max(0.0)).sqrt();
        }
    }

    /// γ − 1 of every material; an error names the first material that is not a gamma-law gas.
    fn gammas(sys: &HydroSystem<'_, D>) -> Result<Vec<f64>, HydroError> {
        sys.materials
            .iter()
            .map(|(_, name, m)| match m.eos.ideal_gamma() {
                Some(g) => Ok(g - 1.0),
                None => Err(HydroError::UnsupportedMaterial {
                    formulation: "psph",
                    material: name.to_string(),
                    reason: format!(
                        "PSPH sums (γ − 1) m u and needs a gamma-law EOS; `{}` is not one \
                         (use sph or fsisph for it)",
                        m.eos.name()
                    ),
                }),
            })
            .collect()
    }

    /// Δ_ij = (γ_i−1)(γ_j−1)u_i u_j [f_ij ∇W_i/P̄_i + f_ji ∇W_j/P̄_j] + ½Π_i∇W_i + ½Π_j∇W_j
    /// (spec §3.2), written so that Δ seen from j is exactly −Δ seen from i, and j's
    /// coefficients are the bits j's own view gives (every product of i and j factors
    /// commutes).
    #[inline(always)]
    fn terms(&self, sys: &HydroSystem<'_, D>, thermo: &Thermo, i: usize, p: &Pair<D>) -> Terms<D> {
        let part = sys.particles;
        let (rho, vel, h, u, mat) = (part.rho(), part.vel(), part.h(), part.u(), part.material());
        let j = p.j;
        let v_ij = vel[i] - vel[j];
        let visc = self.viscosity.pair(&ViscosityPair {
            r_ij: p.r_ij,
            v_ij,
            h_i: h[i],
            h_j: h[j],
            rho_i: rho[i],
            rho_j: rho[j],
            c_i: thermo.sound_speed[i],
            c_j: thermo.sound_speed[j],
            balsara_i: self.lagged.balsara[i],
            balsara_j: self.lagged.balsara[j],
            grad_v_i: &self.lagged.lag[i],
            grad_v_j: &self.lagged.lag[j],
        });
        let g = self.gm1[mat[i].index()] * self.gm1[mat[j].index()] * (u[i] * u[j]);
        // f_ij = 1 − F_i/(m_j u_j); u_j = 0 (cold gas) contributes no pressure, so f is 1
        // (inv_mu = 0 there). P̄ ≤ 0 gives no pressure term (inv_p_bar = 0).
        let f_ij = 1.0 - self.corr[i] * self.inv_mu[j];
        let f_ji = 1.0 - self.corr[j] * self.inv_mu[i];
        let pi_ = g * f_ij * self.inv_p_bar[i];
        let pj_ = g * f_ji * self.inv_p_bar[j];
        let coef_i = pi_ + 0.5 * visc.pi_i;
        let coef_j = pj_ + 0.5 * visc.pi_j;
        Terms {
            delta: p.grad_i * coef_i + p.grad_j * coef_j,
            coef_i,
            coef_j,
            v_ij,
            q_i: visc.pi_i * rho[i] * rho[i],
            q_j: visc.pi_j * rho[j] * rho[j],
        }
    }
}

impl<const D: usize, K: Kernel<D>, Q: ArtificialViscosity<D>> Psph<D, K, Q>
where
    Dim<D>: Dimension<D>,
{
    /// Promote the last evaluation's velocity gradient to the viscosity's copy (spec §2.2) and
    /// compute the Balsara factors from it.
    fn promote_velocity_gradient(&mut self, sys: &HydroSystem<'_, D>, thermo: &Thermo) {
        self.lagged
            .promote(sys, &self.viscosity, &thermo.sound_speed);
    }
}

/// Per-particle sums of PSPH's force loop: dv/dt, du/dt and the kinematic sums.
type Acc<const D: usize> = (Vector<D>, f64, KinAcc<D>);

impl<const D: usize, K: Kernel<D>, Q: ArtificialViscosity<D>> Psph<D, K, Q>
where
    Dim<D>: Dimension<D>,
{
    /// One side's sums of a force-loop pair, seen from `me` (`p` seen from `me`, `delta` the
    /// pair's acceleration factor and `v` the velocity difference seen from `me`): one
    /// expression for both sides, so a pair visited once gives j the bits of j's own visit.
    /// A method, not a closure, so that both calls are inlined (the closure was left out of
    /// line).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn side_sums(
        &self,
        sys: &HydroSystem<'_, D>,
        acc: &mut Acc<D>,
        me: usize,
        p: &Pair<D>,
        delta: &Vector<D>,
        coef: f64,
        v: &Vector<D>,
        q: f64,
    ) {
        let (mass, mat) = (sys.particles.mass(), sys.particles.material());
        let m_ot = mass[p.j];
        acc.0 -= delta * m_ot;
        acc.1 += m_ot * coef * v.dot(&p.grad_i);
        // PSPH's volume element is (γ−1) m u / P̄ (the pressure-energy form), not m/ρ with
        // the smeared summation density: use it for the ideal-h weighting of other-material
        // neighbours (only those: three divisions saved per pair within a material).
        let ratio = if mat[p.j] != mat[me] {
            let vr = self.volume(sys, p.j) / self.volume(sys, me);
            (vr.is_finite() && vr > 0.0).then_some(vr)
        } else {
            None
        };
        acc.2.add_m(p, m_ot);
        acc.2
            .add_weighted(sys, me, p, m_ot, v, q, v.norm_squared(), ratio);
    }
}

impl<const D: usize, K: Kernel<D>, Q: ArtificialViscosity<D>> Formulation<D> for Psph<D, K, Q>
where
    Dim<D>: Dimension<D>,
{
    fn name(&self) -> &'static str {
        "psph"
    }

    fn memory_bytes(&self) -> usize {
        8 * (self.gm1.capacity()
            + self.p_bar.capacity()
            + self.inv_p_bar.capacity()
            + self.inv_mu.capacity()
            + self.corr.capacity()
            + self.inv_h.capacity())
            + self.lagged.bytes()
            + self.cache.bytes()
    }

    fn kernel_extent(&self) -> f64 {
        self.kernel.extent()
    }

    /// Summation density (the form of [`PsphConfig::density_sum`]) for summation materials;
    /// PSPH's forces do not use ρ, but continuity, the viscosity and the ideal h do.
    fn pre_step(&mut self, sys: &HydroSystem<'_, D>, rho: &mut [f64]) -> Result<(), HydroError> {
        Self::gammas(sys)?;
        let scatter = self.config.density_sum == DensitySum::Scatter;
        // 1/h per particle instead of a division per pair (the same bits).
        crate::engine::fill_inv_h(sys.particles.h(), &mut self.inv_h);
        summation_density(
            sys,
            &PairGeometry::of(sys, &self.kernel).with_inv_h(&self.inv_h),
            false,
            scatter,
            self.cache.chunk,
            rho,
        );
        Ok(())
    }

    fn update_aux(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        let n = self.refresh_gammas(sys, thermo)?;
        let n_real = sys.n_real;
        let part = sys.particles;
        let (mass, u, h, mat) = (part.mass(), part.u(), part.h(), part.material());
        crate::engine::fill_inv_h(h, &mut self.inv_h);
        let geo = PairGeometry::of(sys, &self.kernel).with_inv_h(&self.inv_h);
        let gm1 = &self.gm1;
        // x_k = (γ_k − 1) m_k u_k once per particle rather than per pair, in P̄'s buffer (it
        // is overwritten with P̄ once the sums are in).
        let mut x = std::mem::take(&mut self.p_bar);
        x.clear();
        x.extend((0..n).map(|k| gm1[mat[k].index()] * mass[k] * u[k]));
        let nu = D as f64;
        let w0 = self.kernel.w(0.0);
        // P̄, ∂P̄/∂h, n̄, ∂n̄/∂h in one pair loop (spec §3.2), ∂W/∂h = −(ν W + q w'/h^ν)/h.
        // The factors ν, 1/h^ν and 1/h are the same for every pair of row i, so the loop sums
        // Σ x_j W and Σ x_j q w' (and the same without x_j) and ∂/∂h is assembled once per
        // particle: no division per pair.
        // Σ x_j W, Σ x_j q w', Σ W, Σ q w' of one side, seen from `me`, in a symmetric pass
        // (a pair inside a chunk visited once; both sides' kernel values come with it).
        let raw = pair_sums(
            &geo,
            self.cache.chunk,
            (n, n_real),
            [0.0; 4],
            |acc, _, p| {
                let qw = p.q_i * p.dwdq_i;
                let x_j = x[p.j];
                acc[0] += x_j * p.w_i;
                acc[1] += x_j * qw;
                acc[2] += p.w_i;
                acc[3] += qw;
            },
        );
        let sums: Vec<(f64, f64)> = raw
            .into_par_iter()
            .enumerate()
            .map(|(i, [xw, xqw, sw, sqw])| {
                let hd = pow_d::<D>(h[i]);
                let self_w = w0 / hd;
                let pb = x[i] * self_w + xw;
                let dpb = -(nu * pb + xqw / hd) / h[i];
                let nb = self_w + sw;
                let dnb = -(nu * nb + sqw / hd) / h[i];
                let f = 1.0 + h[i] / (nu * nb) * dnb;
                let g = gm1[mat[i].index()];
                let corr = if f.abs() > 1e-12 && g > 0.0 {
                    h[i] / (nu * g * nb * f) * dpb
                } else {
                    0.0
                };
                (pb, corr)
            })
            .collect();
        self.p_bar = x;
        self.p_bar.resize(n, 0.0);
        self.corr.resize(n, 0.0);
        for (i, (pb, c)) in sums.into_iter().enumerate() {
            self.p_bar[i] = pb;
            self.corr[i] = c;
        }
        sys.ghosts.copy_scalar(n_real, &mut self.p_bar);
        sys.ghosts.copy_scalar(n_real, &mut self.corr);
        self.inv_p_bar.clear();
        self.inv_p_bar.extend(
            self.p_bar
                .iter()
                .map(|&p| if p > 0.0 { 1.0 / p } else { 0.0 }),
        );
        self.inv_mu.clear();
        self.inv_mu.extend(
            mass.iter()
                .zip(u)
                .map(|(&m, &e)| if e > 0.0 { 1.0 / (m * e) } else { 0.0 }),
        );
        // P ← P̄, c ← √(γ(γ−1)u) (spec §3.2).
        thermo.pressure[..n].copy_from_slice(&self.p_bar[..n]);
        self.sound_speeds(sys, thermo);
        crate::material::check_finite(part, sys.materials, "pressure", &thermo.pressure[..n_real])?;
        // Size the viscosity's lagged fields to the current particles, ghosts as copies of
        // their owners (idempotent). The promotion of the last evaluation's gradient happens
        // at the start of `evaluate`, so that every pass until then (a leapfrog kick's
        // compatible pass, however often the integrator refreshes these fields) sees exactly
        // what the last evaluation used — which a bitwise restart needs.
        let _ = h;
        self.lagged.fit(sys);
        Ok(())
    }

    /// The start of an RK2 step: the time-step vote reads only the sound speed
    /// c = √(γ(γ−1)u), and P̄ with its correction factors is recomputed after the predictor,
    /// where the forces use it, so this does no pair pass (one P̄ pass per step fewer:
    /// docs/performance.md). Meanwhile the pressure holds the gamma-law EOS value (γ − 1)ρu
    /// of the summed density, the quantity P̄ estimates; the last `update_aux`'s P̄ and
    /// factors are kept.
    fn update_thermo(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        let n = self.refresh_gammas(sys, thermo)?;
        let part = sys.particles;
        let (rho, u, mat) = (part.rho(), part.u(), part.material());
        for (i, p) in thermo.pressure[..n].iter_mut().enumerate() {
            *p = self.gm1[mat[i].index()] * rho[i] * u[i];
        }
        self.sound_speeds(sys, thermo);
        crate::material::check_finite(
            part,
            sys.materials,
            "pressure",
            &thermo.pressure[..sys.n_real],
        )
    }

    fn evaluate(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        out: &mut Derivatives<D>,
    ) -> Result<(), HydroError> {
        let n_real = sys.n_real;
        if out.len() != n_real {
            *out = Derivatives::zeros(n_real);
        }
        self.promote_velocity_gradient(sys, thermo);
        crate::engine::fill_inv_h(sys.particles.h(), &mut self.inv_h);
        let geo = PairGeometry::of(sys, &self.kernel).with_inv_h(&self.inv_h);
        let mut cache = std::mem::take(&mut self.cache);
        // Straight into the copy the next evaluation reads (emptied by the promotion).
        let mut grad_v = std::mem::take(&mut self.lagged.next);
        grad_v.clear();
        grad_v.resize(n_real, Tensor::<D>::zeros());
        let this = &*self;
        let rho = sys.particles.rho();
        // Both sides of a pair through `side_sums`, so a pair visited once gives j exactly the
        // bits of j's own visit.
        let zero: Acc<D> = (Vector::<D>::zeros(), 0.0, KinAcc::<D>::default());
        // One piece of accumulators at a time (`eval_piece`), finished into the outputs
        // before the next (120 B per particle in 2-D, 208 B in 3-D would otherwise exist for
        // all of them at the force loop's end; the pairs are symmetric within a chunk only, so
        // the piece size changes no bit).
        cache.evaluate_sym_chunked(
            &geo,
            this.config.pair_cache,
            (sys.particles.len(), n_real),
            None,
            zero,
            |i, p, acc_i, acc_j, cache| {
                let t = this.terms(sys, thermo, i, p);
                if let Some(c) = cache {
                    c.extend_from_slice(t.delta.as_slice());
                }
                this.side_sums(sys, acc_i, i, p, &t.delta, t.coef_i, &t.v_ij, t.q_i);
                if let Some(acc_j) = acc_j {
                    let pj = p.seen_from_j(i);
                    this.side_sums(sys, acc_j, p.j, &pj, &-t.delta, t.coef_j, &-t.v_ij, t.q_j);
                }
            },
            |lo, accs| {
                for (k, (dv, du, _)) in accs.iter().enumerate() {
                    out.dvdt[lo + k] = *dv;
                    out.dudt[lo + k] = *du;
                }
                finish_kinematics(
                    sys,
                    &this.ideal_h,
                    lo,
                    &accs,
                    |a| &a.2,
                    |i| 1.0 / rho[i],
                    &mut grad_v,
                    out,
                );
            },
        );
        self.cache = cache;
        self.lagged.next = grad_v;
        crate::fsisph::kinematics::check_derivatives(sys, out)
    }

    fn compatible_dudt(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        v_half: &[Vector<D>],
        dudt0: &[f64],
        out: &mut [f64],
    ) {
        let geo = PairGeometry::of(sys, &self.kernel);
        let mass = sys.particles.mass();
        // Same split as classic SPH: the pair's work (v_j^½ − v_i^½)·A_ij with
        // A_ij = −m_j Δ_ij, shared by Owen weights (spec §3.1). Cached per pair: Δ_ij.
        self.cache.compatible_sym(
            &geo,
            (sys.particles.len(), sys.n_real),
            D,
            out,
            |i, p, buf| buf.extend_from_slice(self.terms(sys, thermo, i, p).delta.as_slice()),
            |me, ot, e, from_j| {
                // The values are Δ seen from the visiting particle; Δ_ji = −Δ_ij bitwise.
                let delta = Vector::<D>::from_column_slice(e);
                let delta = if from_j { -delta } else { delta };
                let du = (v_half[ot] - v_half[me]).dot(&(delta * (-mass[ot])));
                owen_weight(dudt0[me], dudt0[ot], du) * du
            },
        );
    }

    fn save_state_into(&self, out: &mut Vec<f64>) {
        // [lagged tensors..., balsara...]: the Balsara factors are computed at the start of an
        // evaluation and read by the compatible passes after it.
        out.clear();
        out.reserve_exact(
            4 + (self.lagged.lag.len() + self.lagged.next.len()) * D * D
                + self.lagged.balsara.len(),
        );
        save_tensors(out, &[&self.lagged.lag, &self.lagged.next]);
        out.push(self.lagged.balsara.len() as f64);
        out.extend_from_slice(&self.lagged.balsara);
    }

    fn restore_state(&mut self, data: &[f64]) -> Result<(), HydroError> {
        self.cache.clear();
        self.lagged.clear();
        if data.is_empty() {
            return Ok(());
        }
        let bad = || HydroError::bad_state(data.len());
        // Split off the trailing [n_balsara, balsara...] block.
        let dd = (D * D) as f64;
        let tensor_len = if data.len() >= 3 {
            1 + 2 + ((data[1] + data[2]) * dd) as usize
        } else {
            return Err(bad());
        };
        if data.len() < tensor_len + 1 {
            return Err(bad());
        }
        let n_bal = data[tensor_len] as usize;
        if data.len() != tensor_len + 1 + n_bal {
            return Err(bad());
        }
        let mut v = restore_tensors::<D>(&data[..tensor_len], 2)?;
        self.lagged.next = v.pop().unwrap_or_default();
        self.lagged.lag = v.pop().unwrap_or_default();
        self.lagged
            .balsara
            .extend_from_slice(&data[tensor_len + 1..]);
        Ok(())
    }

    /// Arms the undo record instead of copying the state: the step's evaluation keeps what
    /// it retires ([`Lagged`]; with [`UndoScope::NextEvaluation`] only what puts the last
    /// gradient back), so `saved` stays empty.
    fn begin_step(&mut self, saved: &mut Vec<f64>, scope: UndoScope) {
        self.lagged.begin_step(saved, scope);
    }

    fn undo_step(&mut self, saved: &[f64]) -> Result<(), HydroError> {
        match self
            .lagged
            .undo("PSPH undoes one evaluation per step and this step made two")?
        {
            // `begin_step` was not called: `saved` is a full copy.
            Undone::RestoreSaved => self.restore_state(saved),
            Undone::Done => {
                self.cache.clear();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::test_scene::{
        Built, Passes, check_against_gather, check_next_evaluation_undo, passes, viscosity,
    };
    use sph_kernels::KernelKind;

    fn run(b: &Built, chunk: usize, cache: bool) -> Passes {
        let config = PsphConfig {
            pair_cache: cache,
            ..PsphConfig::default()
        };
        let mut f = Psph::new(KernelKind::WendlandC4, viscosity(), config);
        f.cache.chunk = chunk;
        passes(b, &mut f)
    }

    /// Chunks of one particle make the symmetric passes a gather; larger chunks compute a
    /// pair inside a chunk once and give j its side from i's visit (tolerances in
    /// `assert_matches`).
    #[test]
    fn symmetric_passes_equal_the_gather() {
        let b = Built::new();
        check_against_gather("psph", |chunk, cache| run(&b, chunk, cache));
    }

    /// PSPH's RK2 undo (the shared lagged fields, no spares) leaves the next evaluation its
    /// bits (`check_next_evaluation_undo`), with and without earlier evaluations.
    #[test]
    fn a_next_evaluation_undo_gives_the_next_evaluation_its_bits() {
        let make = || Psph::new(KernelKind::WendlandC4, viscosity(), PsphConfig::default());
        check_next_evaluation_undo("psph", make, &[0, 1, 2]);
    }

    /// The start-of-step `update_thermo` gives the time-step vote the sound speeds of the
    /// full `update_aux` bit for bit and the gamma-law pressure (γ − 1)ρu, and leaves P̄ as the last `update_aux` made it; an `update_aux` afterwards gives
    /// exactly what it gave before.
    #[test]
    fn update_thermo_skips_the_pair_pass_and_keeps_the_sound_speed() {
        let b = Built::new();
        let sys = b.sys();
        let mut f = Psph::new(KernelKind::WendlandC4, viscosity(), PsphConfig::default());
        let mut full = Thermo::default();
        f.update_aux(&sys, &mut full).unwrap();
        let p_bar = f.smoothed_pressure().to_vec();
        let mut start = Thermo::default();
        f.update_thermo(&sys, &mut start).unwrap();
        assert_eq!(start.sound_speed, full.sound_speed);
        assert_eq!(f.smoothed_pressure(), &p_bar[..]);
        let (rho, u) = (b.p.rho(), b.p.u());
        let gm1 = 5.0 / 3.0 - 1.0;
        for (i, &pr) in start.pressure.iter().enumerate() {
            assert_eq!(pr, gm1 * rho[i] * u[i], "particle {i}");
        }
        let mut again = Thermo::default();
        f.update_aux(&sys, &mut again).unwrap();
        assert_eq!(again.pressure, full.pressure);
        assert_eq!(f.smoothed_pressure(), &p_bar[..]);
    }
}

//! Classic SPH (spec §3.1): summation density with the grad-h correction, the symmetric
//! momentum equation, compatible energy, a linearly corrected velocity gradient for
//! continuity and the viscosity limiter. XSPH is off by default (the paper's comparison runs
//! all use XSPH = false; spec §9 note 4).

use crate::engine::{Pair, PairGeometry, par_fill};
use crate::error::HydroError;
use crate::formulation::{Derivatives, DtVote, Formulation, HydroSystem, Thermo, owen_weight};
use crate::material::{DensityUpdate, evaluate_eos};
use crate::smoothing::{IdealH, SmoothingConfig};
use crate::viscosity::{ArtificialViscosity, ViscosityPair, balsara};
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
}

impl Default for SphConfig {
    fn default() -> Self {
        Self {
            grad_h: true,
            xsph: 0.0,
            density_sum: DensitySum::Scatter,
            smoothing: SmoothingConfig::default(),
        }
    }
}

/// Classic SPH over kernel `K` and viscosity `Q`, monomorphised so the physics inlines into
/// the pair loop.
#[derive(Debug, Clone)]
pub struct ClassicSph<const D: usize, K, Q> {
    kernel: K,
    viscosity: Q,
    config: SphConfig,
    ideal_h: IdealH,
    /// Grad-h factors Ω (real and ghost particles).
    omega: Vec<f64>,
    /// Velocity gradient used by the viscosity (Balsara, limiter): the previous evaluation's,
    /// copied at the next state update (spec §2.2), so that `compatible_dudt` sees exactly
    /// what `evaluate` saw.
    grad_v_lag: Vec<Tensor<D>>,
    grad_v_next: Vec<Tensor<D>>,
    /// Balsara factors from `grad_v_lag`.
    balsara: Vec<f64>,
}

impl<const D: usize, K: Kernel<D>, Q: ArtificialViscosity<D>> ClassicSph<D, K, Q>
where
    Dim<D>: Dimension<D>,
{
    /// A classic-SPH formulation.
    pub fn new(kernel: K, viscosity: Q, config: SphConfig) -> Self {
        let ideal_h = IdealH::new::<K, D>(&kernel, config.smoothing);
        Self {
            kernel,
            viscosity,
            config,
            ideal_h,
            omega: Vec::new(),
            grad_v_lag: Vec::new(),
            grad_v_next: Vec::new(),
            balsara: Vec::new(),
        }
    }

    /// The options.
    pub fn config(&self) -> &SphConfig {
        &self.config
    }

    /// Grad-h factors of the last `update_aux`.
    pub fn omega(&self) -> &[f64] {
        &self.omega
    }

    fn geometry<'a>(&'a self, sys: &HydroSystem<'a, D>) -> PairGeometry<'a, D, K> {
        PairGeometry::of(sys, &self.kernel)
    }

    /// The symmetric pair term Δ_ij = T_i + T_j with T_k = (P_k/(Ω_k ρ_k²) + ½Π_k) ∇W_k
    /// (spec §3.1), plus i's energy coefficient and viscous pressure. Written so that Δ seen
    /// from j is exactly −Δ seen from i.
    #[inline(always)]
    fn pair_delta(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        i: usize,
        p: &Pair<D>,
    ) -> PairTerms<D> {
        let part = sys.particles;
        let (rho, vel, h) = (part.rho(), part.vel(), part.h());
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
            balsara_i: self.balsara_at(i),
            balsara_j: self.balsara_at(j),
            grad_v_i: self.grad_v_at(i),
            grad_v_j: self.grad_v_at(j),
        });
        let coef_i = thermo.pressure[i] / (self.omega[i] * rho[i] * rho[i]) + 0.5 * visc.pi_i;
        let coef_j = thermo.pressure[j] / (self.omega[j] * rho[j] * rho[j]) + 0.5 * visc.pi_j;
        PairTerms {
            delta: p.grad_i * coef_i + p.grad_j * coef_j,
            coef_i,
            v_ij,
            q_i: visc.pi_i * rho[i] * rho[i],
        }
    }

    /// Make the previous evaluation's velocity gradient the viscosity's copy (spec §2.2: the
    /// AV lags the hydro by one evaluation) and compute the Balsara factors from it. Done at
    /// the start of `evaluate`, so every later pass until the next evaluation (the compatible
    /// energy passes) sees exactly the fields this evaluation used, however often the
    /// integrator refreshes the derived fields in between.
    fn promote_velocity_gradient(&mut self, sys: &HydroSystem<'_, D>, thermo: &Thermo) {
        let n = sys.particles.len();
        if self.grad_v_next.len() == sys.n_real {
            std::mem::swap(&mut self.grad_v_lag, &mut self.grad_v_next);
        }
        self.grad_v_lag.resize(n, Tensor::<D>::zeros());
        sys.ghosts.copy_tensor(sys.n_real, &mut self.grad_v_lag);
        self.balsara.resize(n, 1.0);
        if self.viscosity.uses_balsara() {
            let eps2 = self.viscosity.epsilon2();
            let h = sys.particles.h();
            let gv = &self.grad_v_lag;
            let c = &thermo.sound_speed;
            par_fill(&mut self.balsara, |i| balsara(&gv[i], c[i], h[i], eps2));
        }
    }

    #[inline(always)]
    fn balsara_at(&self, i: usize) -> f64 {
        if self.viscosity.uses_balsara() {
            self.balsara[i]
        } else {
            1.0
        }
    }

    #[inline(always)]
    fn grad_v_at(&self, i: usize) -> &Tensor<D> {
        &self.grad_v_lag[i]
    }
}

struct PairTerms<const D: usize> {
    delta: Vector<D>,
    coef_i: f64,
    v_ij: Vector<D>,
    q_i: f64,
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

    fn kernel_extent(&self) -> f64 {
        self.kernel.extent()
    }

    /// Summation density ρ_i = m_i W(0, h_i) + Σ_j m_j W(r_ij, h) for materials with summation
    /// density, with h = h_j (scatter, the reference code's choice, default) or h = h_i
    /// (gather, the textbook form); see [`DensitySum`].
    fn pre_step(&mut self, sys: &HydroSystem<'_, D>, rho: &mut [f64]) -> Result<(), HydroError> {
        let geo = self.geometry(sys);
        let part = sys.particles;
        let mass = part.mass();
        let summation: Vec<bool> = sys
            .materials
            .iter()
            .map(|(_, _, m)| m.density == DensityUpdate::Summation)
            .collect();
        let mat = part.material();
        let density_sum = self.config.density_sum;
        rho[..sys.n_real]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, r)| {
                if !summation[mat[i].index()] {
                    return;
                }
                let mut sum = mass[i] * geo.self_weight(i);
                match density_sum {
                    DensitySum::Gather => geo.for_each_pair(i, |p| sum += mass[p.j] * p.w_i),
                    DensitySum::Scatter => geo.for_each_pair(i, |p| sum += mass[p.j] * p.w_j),
                }
                *r = sum;
            });
        Ok(())
    }

    fn update_aux(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        let n = sys.particles.len();
        thermo.resize(n);
        evaluate_eos(
            sys.particles,
            sys.materials,
            n,
            &mut thermo.pressure,
            &mut thermo.sound_speed,
        )?;
        // Grad-h: Ω_i = −Σ_j q w'(q)/h^D / (D n_i), n_i = Σ_j W_ij + W(0,h_i) (number-density
        // form, spec §3.1); 1 if the particle has no neighbours.
        self.omega.resize(n, 1.0);
        if self.config.grad_h {
            let geo = PairGeometry::of(sys, &self.kernel);
            let h = sys.particles.h();
            let n_real = sys.n_real;
            self.omega[..n_real]
                .par_iter_mut()
                .enumerate()
                .for_each(|(i, om)| {
                    let hd = crate::engine::pow_d::<D>(h[i]);
                    let mut nsum = geo.self_weight(i);
                    let mut dsum = 0.0;
                    let mut any = false;
                    geo.for_each_pair(i, |p| {
                        nsum += p.w_i;
                        dsum += p.q_i * p.dwdq_i / hd;
                        any = true;
                    });
                    *om = if any {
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
        self.grad_v_lag.resize(n, Tensor::<D>::zeros());
        sys.ghosts.copy_tensor(sys.n_real, &mut self.grad_v_lag);
        self.balsara.resize(n, 1.0);
        sys.ghosts.copy_scalar(sys.n_real, &mut self.balsara);
        Ok(())
    }

    fn update_thermo(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        let n = sys.particles.len();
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
        if out.len() != n_real {
            *out = Derivatives::zeros(n_real);
        }
        self.promote_velocity_gradient(sys, thermo);
        let geo = self.geometry(sys);
        let part = sys.particles;
        let (mass, rho, vel, h, mat) = (
            part.mass(),
            part.rho(),
            part.vel(),
            part.h(),
            part.material(),
        );
        let xsph = self.config.xsph;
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
        let this = &*self;
        let accs: Vec<Acc<D>> = (0..n_real)
            .into_par_iter()
            .map(|i| {
                let mut acc = zero;
                geo.for_each_pair(i, |p| {
                    let j = p.j;
                    let t = this.pair_delta(sys, thermo, i, p);
                    acc.dv -= t.delta * mass[j];
                    acc.du += mass[j] * t.coef_i * t.v_ij.dot(&p.grad_i);
                    // Linearly corrected gradient pieces: A = −Σ m_j v_ij ⊗ ∇W_i,
                    // M = −Σ m_j r_ij ⊗ ∇W_i (spec §3.1, continuity).
                    acc.a -= (t.v_ij * p.grad_i.transpose()) * mass[j];
                    acc.m -= (p.r_ij * p.grad_i.transpose()) * mass[j];
                    if p.w_i > 0.0 {
                        acc.n_nb += 1;
                    }
                    // Ideal-h moment, f_ij = 1 within a material, volume ratio across (§5.3).
                    let f = if mat[i] == mat[j] {
                        1.0
                    } else {
                        mass[j] * rho[i] / (mass[i] * rho[j])
                    };
                    acc.moment += f * p.dwdq_i.abs();
                    acc.max_q = acc.max_q.max(t.q_i);
                    acc.max_vij = acc.max_vij.max(t.v_ij.norm_squared());
                    if xsph != 0.0 {
                        let w = 0.5 * (mass[i] / rho[i] * p.w_i + mass[j] / rho[j] * p.w_j);
                        acc.xsph += t.v_ij * w;
                        acc.xsph_w += w;
                    }
                });
                acc
            })
            .collect();
        let ideal = &self.ideal_h;
        out.dvdt
            .par_iter_mut()
            .zip(&accs)
            .for_each(|(o, a)| *o = a.dv);
        out.dudt
            .par_iter_mut()
            .zip(&accs)
            .for_each(|(o, a)| *o = a.du);
        let two_d = 1usize << D;
        out.grad_v
            .par_iter_mut()
            .zip(out.drhodt.par_iter_mut())
            .enumerate()
            .for_each(|(i, (g, dr))| {
                let a = &accs[i];
                let corrected = if a.n_nb > two_d && Dim::<D>::determinant(&a.m).abs() > 1e-10 {
                    Dim::<D>::inverse(&a.m).map(|minv| a.a * minv)
                } else {
                    None
                };
                *g = corrected.unwrap_or(a.a / rho[i]);
                *dr = -rho[i] * g.trace();
            });
        out.h_ideal.par_iter_mut().enumerate().for_each(|(i, hn)| {
            let z = match D {
                1 => accs[i].moment,
                2 => accs[i].moment.sqrt(),
                _ => accs[i].moment.cbrt(),
            };
            *hn = ideal.relax(h[i], z);
        });
        out.max_q
            .par_iter_mut()
            .zip(&accs)
            .for_each(|(o, a)| *o = a.max_q);
        out.max_vij
            .par_iter_mut()
            .zip(&accs)
            .for_each(|(o, a)| *o = a.max_vij.sqrt());
        out.dxdt.par_iter_mut().enumerate().for_each(|(i, o)| {
            let a = &accs[i];
            *o = if xsph != 0.0 {
                let self_w = mass[i] / rho[i] * geo.self_weight(i);
                vel[i] - a.xsph * (xsph / (a.xsph_w + self_w))
            } else {
                vel[i]
            };
        });
        self.grad_v_next.clone_from(&out.grad_v);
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
        out[..sys.n_real]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, o)| {
                let mut du = 0.0;
                geo.for_each_pair(i, |p| {
                    let j = p.j;
                    let t = self.pair_delta(sys, thermo, i, p);
                    // A_ij = −m_j Δ_ij: the acceleration of i due to j. The pair's work on i is
                    // (v_j^½ − v_i^½)·A_ij; j's view of the same pair gives m_i/m_j times it, so
                    // the shares w and 1 − w conserve m_i du_ij in total.
                    let a_ij = t.delta * (-mass[j]);
                    let du_ij = (v_half[j] - v_half[i]).dot(&a_ij);
                    du += owen_weight(dudt0[i], dudt0[j], du_ij) * du_ij;
                });
                *o = du;
            });
    }

    fn particles_changed(&mut self, keep: &[bool], added: usize) {
        // The last evaluation's gradient (per real particle) becomes the viscosity's copy at
        // the next evaluation: keep the survivors' entries, zero for new particles.
        if self.grad_v_next.len() == keep.len() {
            let mut k = keep.iter();
            self.grad_v_next.retain(|_| *k.next().unwrap_or(&true));
            self.grad_v_next
                .extend(std::iter::repeat_n(Tensor::<D>::zeros(), added));
        } else {
            self.grad_v_next.clear();
        }
        // The current copy and the Balsara factors are rebuilt from it at the next evaluation;
        // until then (a leapfrog kick's compatible pass) the survivors keep theirs.
        let n_old = keep.len();
        if self.grad_v_lag.len() >= n_old {
            self.grad_v_lag.truncate(n_old);
            let mut k = keep.iter();
            self.grad_v_lag.retain(|_| *k.next().unwrap_or(&true));
            self.grad_v_lag
                .extend(std::iter::repeat_n(Tensor::<D>::zeros(), added));
        }
        if self.balsara.len() >= n_old {
            self.balsara.truncate(n_old);
            let mut k = keep.iter();
            self.balsara.retain(|_| *k.next().unwrap_or(&true));
            self.balsara.extend(std::iter::repeat_n(1.0, added));
        }
    }

    fn save_state(&self) -> Vec<f64> {
        // Layout: [n_lag, n_next, n_balsara, lag tensors..., next tensors..., balsara...]
        // (tensors column-major). These are the fields the compatible passes after the last
        // evaluation read and that cannot be recomputed from the particles.
        let mut out = vec![
            self.grad_v_lag.len() as f64,
            self.grad_v_next.len() as f64,
            self.balsara.len() as f64,
        ];
        for t in self.grad_v_lag.iter().chain(&self.grad_v_next) {
            out.extend_from_slice(t.as_slice());
        }
        out.extend_from_slice(&self.balsara);
        out
    }

    fn restore_state(&mut self, data: &[f64]) -> Result<(), HydroError> {
        self.grad_v_lag.clear();
        self.grad_v_next.clear();
        self.balsara.clear();
        if data.is_empty() {
            return Ok(());
        }
        let bad = || HydroError::OutOfRange {
            key: "formulation state",
            value: data.len() as f64,
            allowed: "the layout written by save_state",
        };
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
        self.grad_v_lag.extend(chunks.by_ref().take(n_lag));
        self.grad_v_next.extend(chunks);
        self.balsara.extend_from_slice(bal);
        Ok(())
    }

    fn dt_vote(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        derivs: &Derivatives<D>,
        cfl: f64,
    ) -> DtVote {
        let part = sys.particles;
        let n_per_h = self.config.smoothing.n_per_h;
        (0..sys.n_real)
            .into_par_iter()
            .map(|i| particle_dt_vote(i, part.h()[i] / n_per_h, thermo, part.rho()[i], derivs))
            .reduce(DtVote::unconstrained, DtVote::min)
            .scaled(cfl)
    }
}

impl DtVote {
    fn scaled(mut self, cfl: f64) -> Self {
        self.dt *= cfl;
        self
    }
}

/// The per-particle time-step criteria of spec §4.3 with length ℓ = h/n_perh: sound speed
/// ℓ/c, viscosity ℓ/√(Q_max/ρ), velocity divergence 1/|∇·v|, acceleration √(ℓ/|a|) (the
/// usual Monaghan form; the reference code's 0.1·max(ℓ/|v|, |v|/|a|) is not used) and pair
/// velocity ℓ/max|v_ij|. Shared by every formulation.
pub fn particle_dt_vote<const D: usize>(
    i: usize,
    ell: f64,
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
    vote(ell / thermo.sound_speed[i].max(1e-300), "sound speed");
    if d.max_q[i] > 0.0 {
        vote(ell / (d.max_q[i] / rho).sqrt(), "viscosity");
    }
    let div = d.grad_v[i].trace().abs();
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

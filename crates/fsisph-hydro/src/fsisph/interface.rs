//! The FSISPH interface model (paper §III-B, spec §1.5g): an interface *state* (how the
//! line-of-centres and tangential components of the interface velocity are averaged) and an
//! interface *condition* (slip or no-slip: how each particle's interface velocity and the
//! interface stress are rebuilt from that state).
//!
//! Every pair is described from particle i ([`InterfacePair`]); all implementations are
//! written so that describing the same pair from j (r̂ negated, i and j exchanged) gives the
//! same interface velocities with the roles exchanged, bitwise. That is what makes the
//! FSISPH pair forces exactly antisymmetric (momentum conservation) and the compatible
//! energy split exactly conservative.

use serde::{Deserialize, Serialize};
use sph_core::{SymTensor, Vector};

/// Smallest modulus/impedance used as a weight (spec §1.5: "tiny", machine ε), so that two
/// moduli of zero still give a finite average.
const TINY: f64 = f64::EPSILON;

/// One pair as the interface model sees it, from particle i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterfacePair<const D: usize> {
    /// r̂_ij = (r_i − r_j)/|r_i − r_j| (points from j to i).
    pub r_hat: Vector<D>,
    /// Velocity of i.
    pub v_i: Vector<D>,
    /// Velocity of j.
    pub v_j: Vector<D>,
    /// Densities.
    pub rho_i: f64,
    /// Density of j.
    pub rho_j: f64,
    /// Volumes m/ρ.
    pub vol_i: f64,
    /// Volume of j.
    pub vol_j: f64,
    /// Longitudinal (P-wave) moduli K + 4μ/3 (spec §1.5: FSISPH's "bulk modulus").
    pub modulus_i: f64,
    /// Longitudinal modulus of j.
    pub modulus_j: f64,
    /// Shear moduli μ.
    pub shear_i: f64,
    /// Shear modulus of j.
    pub shear_j: f64,
    /// |∇W_i| (kernel with h_i).
    pub grad_i: f64,
    /// |∇W_j| (kernel with h_j).
    pub grad_j: f64,
    /// Pressure of i at the pair mid-point (linearly reconstructed where available).
    pub p_i: f64,
    /// Pressure of j at the mid-point.
    pub p_j: f64,
}

impl<const D: usize> InterfacePair<D> {
    /// The same pair described from j.
    pub fn swapped(&self) -> Self {
        Self {
            r_hat: -self.r_hat,
            v_i: self.v_j,
            v_j: self.v_i,
            rho_i: self.rho_j,
            rho_j: self.rho_i,
            vol_i: self.vol_j,
            vol_j: self.vol_i,
            modulus_i: self.modulus_j,
            modulus_j: self.modulus_i,
            shear_i: self.shear_j,
            shear_j: self.shear_i,
            grad_i: self.grad_j,
            grad_j: self.grad_i,
            p_i: self.p_j,
            p_j: self.p_i,
        }
    }

    /// Line-of-centres components u_k = v_k·r̂ (paper eq. 14, its "parallel" component).
    #[inline(always)]
    pub fn normal_components(&self) -> (f64, f64) {
        (self.v_i.dot(&self.r_hat), self.v_j.dot(&self.r_hat))
    }

    /// Shear is negligible when max(μ_i, μ_j) < 1e-9 min(K_i, K_j) (fluids, spec §1.5a);
    /// the tangential weights then fall back to the normal ones (eq. 17 would be 0/0).
    #[inline(always)]
    pub fn negligible_shear(&self) -> bool {
        self.shear_i.max(self.shear_j) < 1e-9 * self.modulus_i.min(self.modulus_j)
    }
}

/// The interface state: normal component u* (along r̂_ij) and tangential part w*.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterfaceVelocity<const D: usize> {
    /// u* along r̂_ij.
    pub normal: f64,
    /// w*, orthogonal to r̂_ij.
    pub tangential: Vector<D>,
}

/// How the interface velocity of a pair of different materials is averaged.
///
/// Contract (checked by the property tests): for identical materials and geometry the state
/// is the mean velocity; it is a weighted mean, so each component lies between the two
/// particles' (plus, for [`AcousticHllc`], the pressure-jump term); describing the pair from
/// j ([`InterfacePair::swapped`]) gives `normal` negated and `tangential` unchanged, bitwise.
///
/// ```
/// use fsisph_hydro::{InterfacePair, InterfaceState, ModulusWeighted};
/// use sph_core::Vector;
/// let p = InterfacePair::<2> {
///     r_hat: Vector::<2>::new(1.0, 0.0), v_i: Vector::<2>::new(1.0, 0.5),
///     v_j: Vector::<2>::new(-1.0, 0.0), rho_i: 1000.0, rho_j: 1.0, vol_i: 1e-3,
///     vol_j: 1.0, modulus_i: 2e9, modulus_j: 1.4e5, shear_i: 0.0, shear_j: 0.0,
///     grad_i: 1.0, grad_j: 1.0, p_i: 1e5, p_j: 1e5,
/// };
/// let s = ModulusWeighted { volume_gradient_weights: true }.state(&p);
/// // The stiff, dense water particle barely moves: the interface follows it.
/// assert!(s.normal > 0.0 && s.normal <= 1.0);
/// let back = ModulusWeighted { volume_gradient_weights: true }.state(&p.swapped());
/// assert_eq!(back.normal, -s.normal);
/// ```
pub trait InterfaceState<const D: usize>: Send + Sync + std::fmt::Debug {
    /// Name for logs.
    fn name(&self) -> &'static str;
    /// The interface velocity state of a pair of different materials.
    fn state(&self, p: &InterfacePair<D>) -> InterfaceVelocity<D>;
}

/// Weighted mean with weights c_i, c_j written as (c_i x_i + c_j x_j)/(c_i + c_j): the
/// expression is the same, bitwise, with i and j exchanged (addition commutes).
#[inline(always)]
fn wmean(ci: f64, xi: f64, cj: f64, xj: f64) -> f64 {
    (ci * xi + cj * xj) / (ci + cj)
}

#[inline(always)]
fn wmean_v<const D: usize>(ci: f64, xi: &Vector<D>, cj: f64, xj: &Vector<D>) -> Vector<D> {
    (xi * ci + xj * cj) / (ci + cj)
}

/// The paper's modulus-weighted average (eq. 16–17, derived in appendix eq. 31–35):
/// u* = (K_i V_j |∇W_i| u_i + K_j V_i |∇W_j| u_j)/(K_i V_j |∇W_i| + K_j V_i |∇W_j|), the same with
/// the shear moduli for the tangential part. With `volume_gradient_weights = false` the
/// V|∇W| factors are dropped (the reference code's `ModulusInterface`, spec §1.12 item 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModulusWeighted {
    /// Include the V_j|∇W_i| factors of eq. 16 (the paper) or weight by the moduli only.
    pub volume_gradient_weights: bool,
}

impl<const D: usize> InterfaceState<D> for ModulusWeighted {
    fn name(&self) -> &'static str {
        "modulus"
    }
    #[inline]
    fn state(&self, p: &InterfacePair<D>) -> InterfaceVelocity<D> {
        let (gi, gj) = if self.volume_gradient_weights {
            (p.vol_j * p.grad_i, p.vol_i * p.grad_j)
        } else {
            (1.0, 1.0)
        };
        let (u_i, u_j) = p.normal_components();
        let ci = (p.modulus_i + TINY) * gi;
        let cj = (p.modulus_j + TINY) * gj;
        let w_i = p.v_i - p.r_hat * u_i;
        let w_j = p.v_j - p.r_hat * u_j;
        let (si, sj) = if p.negligible_shear() {
            (ci, cj)
        } else {
            ((p.shear_i + TINY) * gi, (p.shear_j + TINY) * gj)
        };
        InterfaceVelocity {
            normal: wmean(ci, u_i, cj, u_j),
            tangential: wmean_v(si, &w_i, sj, &w_j),
        }
    }
}

/// The reference code's acoustic (linearised HLLC) contact state (spec §1.5g): impedances
/// C = √(ρ K*) and C_s = √(ρ μ), u* = (C_i u_i + C_j u_j)/(C_i + C_j) + (P_j − P_i)/(C_i + C_j)
/// (higher pressure on j's side pushes the contact towards i), w* impedance-weighted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AcousticHllc;

impl<const D: usize> InterfaceState<D> for AcousticHllc {
    fn name(&self) -> &'static str {
        "hllc"
    }
    #[inline]
    fn state(&self, p: &InterfacePair<D>) -> InterfaceVelocity<D> {
        let (u_i, u_j) = p.normal_components();
        let ci = (p.rho_i * p.modulus_i).sqrt() + TINY;
        let cj = (p.rho_j * p.modulus_j).sqrt() + TINY;
        let w_i = p.v_i - p.r_hat * u_i;
        let w_j = p.v_j - p.r_hat * u_j;
        let (si, sj) = if p.negligible_shear() {
            (ci, cj)
        } else {
            (
                (p.rho_i * p.shear_i).sqrt() + TINY,
                (p.rho_j * p.shear_j).sqrt() + TINY,
            )
        };
        InterfaceVelocity {
            normal: wmean(ci, u_i, cj, u_j) + (p.p_j - p.p_i) / (ci + cj),
            tangential: wmean_v(si, &w_i, sj, &w_j),
        }
    }
}

/// The interface state methods a scene can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum InterfaceMethod {
    /// Paper eq. 16–17 ([`ModulusWeighted`]).
    Modulus {
        /// See [`ModulusWeighted::volume_gradient_weights`].
        volume_gradient_weights: bool,
    },
    /// Acoustic HLLC ([`AcousticHllc`]).
    Hllc,
    /// No interface state: the mean velocity for every pair (the reference `NoInterface`).
    None,
}

impl<const D: usize> InterfaceState<D> for InterfaceMethod {
    fn name(&self) -> &'static str {
        match self {
            InterfaceMethod::Modulus { .. } => "modulus",
            InterfaceMethod::Hllc => "hllc",
            InterfaceMethod::None => "none",
        }
    }
    #[inline]
    fn state(&self, p: &InterfacePair<D>) -> InterfaceVelocity<D> {
        match *self {
            InterfaceMethod::Modulus {
                volume_gradient_weights,
            } => ModulusWeighted {
                volume_gradient_weights,
            }
            .state(p),
            InterfaceMethod::Hllc => AcousticHllc.state(p),
            InterfaceMethod::None => {
                let (u_i, u_j) = p.normal_components();
                let vm = (p.v_i + p.v_j) * 0.5;
                let um = 0.5 * (u_i + u_j);
                InterfaceVelocity {
                    normal: um,
                    tangential: vm - p.r_hat * um,
                }
            }
        }
    }
}

/// Pressure and deviatoric stress of one side, σ = S − P I.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SideStress<const D: usize> {
    /// Pressure.
    pub p: f64,
    /// Deviatoric stress (`None` = zero, the fluid case).
    pub s: Option<SymTensor<D>>,
}

impl<const D: usize> SideStress<D> {
    /// n·σ·n for a unit vector n.
    #[inline]
    pub fn normal_stress(&self, n: &Vector<D>) -> f64 {
        let sn = match &self.s {
            Some(s) => (s.as_tensor() * n).dot(n),
            None => 0.0,
        };
        sn - self.p
    }
}

/// An interface condition: how the two particles' interface velocities and the interface
/// stress follow from the interface state.
///
/// Contract: identical materials at rest relative to each other give the mean velocity for
/// both particles; `velocities` of the swapped pair returns the two velocities exchanged,
/// bitwise; `stress` is symmetric in (i, j).
///
/// ```
/// use fsisph_hydro::{InterfaceCondition, InterfacePair, InterfaceVelocity, Slip, NoSlip};
/// use sph_core::Vector;
/// let p = InterfacePair::<2> {
///     r_hat: Vector::<2>::new(1.0, 0.0), v_i: Vector::<2>::new(0.0, 1.0),
///     v_j: Vector::<2>::new(0.0, -1.0), rho_i: 1.0, rho_j: 1.0, vol_i: 1.0, vol_j: 1.0,
///     modulus_i: 1.0, modulus_j: 1.0, shear_i: 0.0, shear_j: 0.0, grad_i: 1.0, grad_j: 1.0,
///     p_i: 1.0, p_j: 1.0,
/// };
/// let s = InterfaceVelocity { normal: 0.0, tangential: Vector::<2>::zeros() };
/// // Slip: each particle keeps its own tangential velocity, so shear is not resisted.
/// let (vi, vj) = Slip.velocities(&p, &s);
/// assert_eq!((vi, vj), (p.v_i, p.v_j));
/// // No-slip: both share the averaged tangential velocity.
/// let (vi, vj) = NoSlip.velocities(&p, &s);
/// assert_eq!(vi, vj);
/// ```
pub trait InterfaceCondition<const D: usize>: Send + Sync + std::fmt::Debug {
    /// Name for logs.
    fn name(&self) -> &'static str;
    /// True if the condition lets the materials slide (the viscosity is then reduced, eq. 27).
    fn slips(&self) -> bool;
    /// Interface velocities (v*_i, v*_j) (paper eq. 18 / 20).
    fn velocities(&self, p: &InterfacePair<D>, s: &InterfaceVelocity<D>) -> (Vector<D>, Vector<D>);
    /// The interface stress σ* that replaces both σ_i and σ_j in eq. 8 (paper eq. 19 / 21);
    /// `n_i`, `n_j` are the particles' unit interface normals.
    fn stress(
        &self,
        p: &InterfacePair<D>,
        i: &SideStress<D>,
        j: &SideStress<D>,
        n_i: &Vector<D>,
        n_j: &Vector<D>,
    ) -> SideStress<D>;
}

/// Slip (paper eq. 18–19, with "r̂_i" read as r̂_ij, spec §1.12 item 6): v*_k = u* r̂ + v_k^⊥;
/// σ* = I (n_i·σ_i·n_i ρ_j + n_j·σ_j·n_j ρ_i)/(ρ_i + ρ_j), an isotropic stress that cannot
/// transmit shear.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Slip;

/// No-slip (paper eq. 20–21): v* = u* r̂ + w* for both; σ* = (σ_i ρ_j + σ_j ρ_i)/(ρ_i + ρ_j).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct NoSlip;

impl<const D: usize> InterfaceCondition<D> for Slip {
    fn name(&self) -> &'static str {
        "slip"
    }
    fn slips(&self) -> bool {
        true
    }
    #[inline]
    fn velocities(&self, p: &InterfacePair<D>, s: &InterfaceVelocity<D>) -> (Vector<D>, Vector<D>) {
        let (u_i, u_j) = p.normal_components();
        let n = p.r_hat * s.normal;
        // v_k^⊥ = v_k − u_k r̂ (eq. 15).
        (n + (p.v_i - p.r_hat * u_i), n + (p.v_j - p.r_hat * u_j))
    }
    #[inline]
    fn stress(
        &self,
        p: &InterfacePair<D>,
        i: &SideStress<D>,
        j: &SideStress<D>,
        n_i: &Vector<D>,
        n_j: &Vector<D>,
    ) -> SideStress<D> {
        let si = i.normal_stress(n_i);
        let sj = j.normal_stress(n_j);
        SideStress {
            p: -((si * p.rho_j + sj * p.rho_i) / (p.rho_i + p.rho_j)),
            s: None,
        }
    }
}

impl<const D: usize> InterfaceCondition<D> for NoSlip {
    fn name(&self) -> &'static str {
        "no-slip"
    }
    fn slips(&self) -> bool {
        false
    }
    #[inline]
    fn velocities(&self, p: &InterfacePair<D>, s: &InterfaceVelocity<D>) -> (Vector<D>, Vector<D>) {
        let v = p.r_hat * s.normal + s.tangential;
        (v, v)
    }
    #[inline]
    fn stress(
        &self,
        p: &InterfacePair<D>,
        i: &SideStress<D>,
        j: &SideStress<D>,
        _n_i: &Vector<D>,
        _n_j: &Vector<D>,
    ) -> SideStress<D> {
        let den = p.rho_i + p.rho_j;
        let s = match (&i.s, &j.s) {
            (None, None) => None,
            (a, b) => {
                let z = SymTensor::<D>::zeros();
                let a = a.unwrap_or(z);
                let b = b.unwrap_or(z);
                Some((a * p.rho_j + b * p.rho_i) * (1.0 / den))
            }
        };
        SideStress {
            p: (i.p * p.rho_j + j.p * p.rho_i) / den,
            s,
        }
    }
}

/// Slip or no-slip, as a scene names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConditionKind {
    /// [`Slip`].
    #[default]
    Slip,
    /// [`NoSlip`].
    NoSlip,
}

impl<const D: usize> InterfaceCondition<D> for ConditionKind {
    fn name(&self) -> &'static str {
        match self {
            ConditionKind::Slip => "slip",
            ConditionKind::NoSlip => "no-slip",
        }
    }
    fn slips(&self) -> bool {
        matches!(self, ConditionKind::Slip)
    }
    #[inline]
    fn velocities(&self, p: &InterfacePair<D>, s: &InterfaceVelocity<D>) -> (Vector<D>, Vector<D>) {
        match self {
            ConditionKind::Slip => Slip.velocities(p, s),
            ConditionKind::NoSlip => NoSlip.velocities(p, s),
        }
    }
    #[inline]
    fn stress(
        &self,
        p: &InterfacePair<D>,
        i: &SideStress<D>,
        j: &SideStress<D>,
        n_i: &Vector<D>,
        n_j: &Vector<D>,
    ) -> SideStress<D> {
        match self {
            ConditionKind::Slip => Slip.stress(p, i, j, n_i, n_j),
            ConditionKind::NoSlip => NoSlip.stress(p, i, j, n_i, n_j),
        }
    }
}

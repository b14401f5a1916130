//! The Jaumann deviatoric stress rate, the von Mises radial return and the per-particle
//! stress update (paper eq. 7 corrected; spec §1.6 and §6).

use crate::error::StrengthError;
use crate::model::check_len;
use sph_core::{Dim, Dimension, SymTensor, Tensor};

/// Jaumann deviatoric stress rate (paper eq. 7, corrected; spec §1.6, §6):
///
/// Ṡ = 2μ (D − tr(D)/3 · I) + Ω S − S Ω,
///
/// with L = `grad_v`, (∇v)_ab = ∂v_a/∂x_b, D = ½(L + Lᵀ) and Ω = ½(L − Lᵀ) (spec §0).
///
/// Corrections to the paper's eq. 7: the paper writes tr(ε̇) I without the 1/3, and its
/// rotation terms S Rᵀ + R Sᵀ are ambiguous; the reference code's `sym(ΩS + SΩ)` is
/// identically zero for skew Ω (spec §1.6; fixed upstream in Spheral PR #507). This is the
/// objective form, for which a rigid rotation S(t) = R S0 Rᵀ with Ṙ = Ω R is exact.
///
/// **Plane strain / uniaxial strain.** For D < 3 the out-of-plane rows of L are zero, so the
/// 1/3 is kept (the deviator of the 3-D strain rate, [`Dimension::deviatoric_3d`]): the rate
/// of the implied component(s) is then −tr(Ṡ) (2-D) or −tr(Ṡ)/2 (1-D), consistent with
/// [`Dimension::implied_transverse`]. In 2-D Ω has only the xy component, so the spin term
/// rotates the in-plane block only; it is traceless there, and the implied S_zz is not
/// rotated. In 1-D there is no rotation.
///
/// **Symmetry.** For symmetric S and skew Ω, (ΩS − SΩ)ᵀ = SᵀΩᵀ − ΩᵀSᵀ = −SΩ + ΩS, so the
/// spin term is symmetric; its computed value differs from symmetric only by round-off,
/// which [`SymTensor::symmetric_part`] removes.
///
/// `mu` is not checked here (this is the per-particle hot path); strength models guarantee
/// a finite μ ≥ 0.
pub fn jaumann_rate<const D: usize>(grad_v: &Tensor<D>, s: &SymTensor<D>, mu: f64) -> SymTensor<D>
where
    Dim<D>: Dimension<D>,
{
    let strain_rate = SymTensor::symmetric_part(grad_v);
    let spin: Tensor<D> = (grad_v - grad_v.transpose()) * 0.5;
    let st = s.as_tensor();
    // Paper eq. 7 with the missing 1/3 (spec §1.6): 2μ dev₃(D).
    let elastic = Dim::<D>::deviatoric_3d(&strain_rate) * (2.0 * mu);
    // Jaumann spin terms ΩS − SΩ (spec §1.6, §6).
    let rotation = SymTensor::symmetric_part(&(spin * st - st * spin));
    elastic + rotation
}

/// The von Mises equivalent stress σ_eq = √(3 J₂) of a deviator, with J₂ of the full 3-D
/// deviator including the implied components (spec §6): J₂ = ¾ S_xx² (1-D),
/// ½(S:S + (tr S)²) (2-D), ½ S:S (3-D).
pub fn von_mises<const D: usize>(s: &SymTensor<D>) -> f64
where
    Dim<D>: Dimension<D>,
{
    (3.0 * Dim::<D>::j2(s)).sqrt()
}

/// Outcome of a radial return (or of [`advance_stress`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReturnResult<const D: usize> {
    /// The deviatoric stress after the return, on or inside the yield surface.
    pub stress: SymTensor<D>,
    /// Increment of equivalent plastic strain, (1 − f) σ_eq / (3μ) (0 if μ = 0 or elastic).
    pub plastic_strain_increment: f64,
    /// `true` if the trial stress lay outside the yield surface and was scaled back.
    pub yielded: bool,
}

/// von Mises radial return (spec §6, Spheral `PlasticStrainPolicy`):
///
/// σ_eq = √(3 J₂(S)), f = min(1, max(0, Y)/σ_eq), S ← f S, ε_p += (1 − f) σ_eq / (3μ) if μ > 0.
///
/// A stress on or inside the yield surface (σ_eq ≤ max(0, Y)) is returned bitwise
/// unchanged; this also covers S = 0 with Y = 0, so nothing divides by zero. A NaN `y` is
/// treated as 0 (full return), since `f64::max` picks the non-NaN operand.
///
/// For a trial stress S_trial = S_n + 2μ Δε (elastic predictor), (σ_eq − Y)/(3μ) is the
/// equivalent plastic strain increment of J2 flow theory.
pub fn radial_return<const D: usize>(s: &SymTensor<D>, mu: f64, y: f64) -> ReturnResult<D>
where
    Dim<D>: Dimension<D>,
{
    let y = y.max(0.0);
    let sigma_eq = von_mises(s);
    // A NaN σ_eq leaves the stress untouched: a NaN stress is the integrator's error to
    // report, and scaling it would not help.
    if sigma_eq.is_nan() || sigma_eq <= y {
        return ReturnResult {
            stress: *s,
            plastic_strain_increment: 0.0,
            yielded: false,
        };
    }
    let f = y / sigma_eq;
    // (1 − f) σ_eq = σ_eq − Y; the difference form avoids the cancellation in 1 − f when
    // the trial stress is just outside the surface.
    let increment = if mu > 0.0 {
        (sigma_eq - y) / (3.0 * mu)
    } else {
        0.0
    };
    ReturnResult {
        stress: *s * f,
        plastic_strain_increment: increment,
        yielded: true,
    }
}

/// One deviatoric-stress update for a particle, as the integrator calls it (spec §6):
/// S ← S + dt Ṡ; in 3-D the round-off trace is then removed (S ← S − tr(S)/3 · I; in 1-D and
/// 2-D the stored trace is minus the implied components and is kept); then
/// [`radial_return`] with μ and Y.
///
/// ```
/// use sph_core::SymTensor;
/// use sph_strength::{advance_stress, von_mises};
///
/// let mut rate = SymTensor::<3>::zeros();
/// rate.set(0, 1, 1e12); // shear stress rate, Pa/s
/// let r = advance_stress(&SymTensor::zeros(), &rate, 1e-3, 30e9, 1e9);
/// assert!(r.yielded); // trial σ_eq = √3 · 1e9 > Y = 1e9
/// assert!((von_mises(&r.stress) - 1e9).abs() < 1e-3);
/// ```
pub fn advance_stress<const D: usize>(
    s: &SymTensor<D>,
    s_dot: &SymTensor<D>,
    dt: f64,
    mu: f64,
    y: f64,
) -> ReturnResult<D>
where
    Dim<D>: Dimension<D>,
{
    let mut trial = *s + *s_dot * dt;
    if Dim::<D>::N_IMPLIED == 0 {
        // 3-D: nothing is implied, so the stored block must be traceless (spec §6).
        trial -= SymTensor::from_scalar(trial.trace() / 3.0);
    }
    radial_return(&trial, mu, y)
}

/// [`advance_stress`] over particle slices: updates `stress[i]` and adds the plastic strain
/// increment to `plastic_strain[i]`. Returns the number of particles that yielded.
///
/// Errors if `dt` is negative or not finite, or if a slice length differs from
/// `stress.len()`.
pub fn advance_stress_all<const D: usize>(
    stress: &mut [SymTensor<D>],
    plastic_strain: &mut [f64],
    rate: &[SymTensor<D>],
    mu: &[f64],
    y: &[f64],
    dt: f64,
) -> Result<usize, StrengthError>
where
    Dim<D>: Dimension<D>,
{
    if !(dt.is_finite() && dt >= 0.0) {
        return Err(StrengthError::InvalidParameter {
            name: "dt",
            value: dt,
            allowed: "[0, inf)",
        });
    }
    let n = stress.len();
    check_len("plastic_strain", n, plastic_strain.len())?;
    check_len("rate", n, rate.len())?;
    check_len("mu", n, mu.len())?;
    check_len("y", n, y.len())?;
    let mut yielded = 0;
    for ((((s, e), r), &mu_i), &y_i) in stress
        .iter_mut()
        .zip(plastic_strain.iter_mut())
        .zip(rate)
        .zip(mu)
        .zip(y)
    {
        let out = advance_stress(s, r, dt, mu_i, y_i);
        *s = out.stress;
        *e += out.plastic_strain_increment;
        yielded += usize::from(out.yielded);
    }
    Ok(yielded)
}

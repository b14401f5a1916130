use crate::tensor::{SymTensor, Tensor};
use std::f64::consts::PI;
use std::fmt::Debug;

/// Zero-sized marker for the number of spatial dimensions. Generic physics code is written
/// once over `const D: usize` with the single bound `Dim<D>: Dimension<D>`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Dim<const D: usize>;

/// Per-dimension constants and the operations whose form depends on `D`.
///
/// Implemented for `Dim<1>`, `Dim<2>` and `Dim<3>` only.
///
/// **Plane strain.** Materials are three-dimensional even when the simulation is not. In
/// 2-D the strain rate has no out-of-plane component (D_zz = 0, plane strain) but the
/// deviatoric stress does: because S is traceless in 3-D, S_zz = −(S_xx + S_yy). In 1-D
/// (uniaxial strain) the two transverse components are equal, S_yy = S_zz = −S_xx/2.
/// [`Dimension::implied_transverse`] returns that implied component and
/// [`Dimension::deviator_contraction`] the full 3-D S:S including it (spec §6).
///
/// ```
/// use sph_core::{Dim, Dimension, SymTensor};
/// let mut s = SymTensor::<2>::zeros();
/// s.set(0, 0, 2.0);
/// s.set(1, 1, -0.5);
/// // S_zz = -(2 - 0.5) = -1.5, so S:S = 4 + 0.25 + 2.25.
/// assert_eq!(Dim::<2>::implied_transverse(&s), -1.5);
/// assert_eq!(Dim::<2>::deviator_contraction(&s), 6.5);
/// assert_eq!(Dim::<2>::j2(&s), 3.25);
/// ```
pub trait Dimension<const D: usize>: Copy + Debug + Default + Send + Sync + 'static {
    /// Number of independent components of a symmetric tensor: 1, 3, 6.
    const NSYM: usize;
    /// Number of independent components of a rotation (skew tensor): 0, 1, 3.
    const NROT: usize;
    /// Volume of the unit ball: 2, π, 4π/3.
    const UNIT_BALL: f64;
    /// Surface measure of the unit sphere S_D (the radial-integration factor
    /// ∫ f(|x|) d^D x = S_D ∫ f(r) r^{D−1} dr): 2, 2π, 4π.
    const UNIT_SPHERE: f64;

    /// Inverse of a general tensor, or `None` if it is singular.
    fn inverse(t: &Tensor<D>) -> Option<Tensor<D>>;

    /// Determinant of a general tensor.
    fn determinant(t: &Tensor<D>) -> f64;

    /// Eigenvalues of a symmetric tensor, in ascending order (length D).
    fn eigenvalues(s: &SymTensor<D>) -> [f64; D];

    /// Largest eigenvalue of a symmetric tensor.
    fn max_eigenvalue(s: &SymTensor<D>) -> f64 {
        Self::eigenvalues(s)[D - 1]
    }

    /// The implied out-of-plane diagonal component of a deviatoric tensor stored in D
    /// dimensions: −tr S in 2-D (S_zz), −tr S / 2 in 1-D (each of S_yy and S_zz), 0 in 3-D
    /// (nothing is implied).
    fn implied_transverse(s: &SymTensor<D>) -> f64;

    /// Number of implied diagonal components: 2 in 1-D, 1 in 2-D, 0 in 3-D.
    const N_IMPLIED: usize = 3 - D;

    /// Full three-dimensional double contraction S:S of a deviator, implied components
    /// included: 3/2 S_xx² (1-D), S:S + (tr S)² (2-D), S:S (3-D).
    fn deviator_contraction(s: &SymTensor<D>) -> f64 {
        let t = Self::implied_transverse(s);
        s.double_dot(s) + Self::N_IMPLIED as f64 * t * t
    }

    /// Second invariant J₂ = ½ S:S of the full 3-D deviator (spec §6): ¾ S_xx² in 1-D,
    /// ½(S:S + (tr S)²) in 2-D, ½ S:S in 3-D.
    fn j2(s: &SymTensor<D>) -> f64 {
        0.5 * Self::deviator_contraction(s)
    }

    /// The deviatoric part of a symmetric tensor in the 3-D sense, T − tr(T)/3 · I, where the
    /// out-of-plane components of T are zero (plane strain / uniaxial strain). This is the
    /// projection the stress rate uses (paper eq. 7 with its missing 1/3, spec §1.6): it is
    /// *not* traceless within the stored D×D block for D < 3; its trace there equals minus the
    /// implied component(s), consistent with [`Dimension::implied_transverse`].
    fn deviatoric_3d(t: &SymTensor<D>) -> SymTensor<D> {
        *t - SymTensor::from_scalar(t.trace() / 3.0)
    }
}

impl Dimension<1> for Dim<1> {
    const NSYM: usize = 1;
    const NROT: usize = 0;
    const UNIT_BALL: f64 = 2.0;
    const UNIT_SPHERE: f64 = 2.0;

    fn inverse(t: &Tensor<1>) -> Option<Tensor<1>> {
        t.try_inverse()
    }
    fn determinant(t: &Tensor<1>) -> f64 {
        t[(0, 0)]
    }
    fn eigenvalues(s: &SymTensor<1>) -> [f64; 1] {
        [s.get(0, 0)]
    }
    fn implied_transverse(s: &SymTensor<1>) -> f64 {
        -0.5 * s.trace()
    }
}

impl Dimension<2> for Dim<2> {
    const NSYM: usize = 3;
    const NROT: usize = 1;
    const UNIT_BALL: f64 = PI;
    const UNIT_SPHERE: f64 = 2.0 * PI;

    fn inverse(t: &Tensor<2>) -> Option<Tensor<2>> {
        t.try_inverse()
    }
    fn determinant(t: &Tensor<2>) -> f64 {
        t.determinant()
    }
    fn eigenvalues(s: &SymTensor<2>) -> [f64; 2] {
        // Closed form; written to avoid cancellation when the tensor is nearly isotropic.
        let (a, b, d) = (s.get(0, 0), s.get(0, 1), s.get(1, 1));
        let mean = 0.5 * (a + d);
        let half_diff = 0.5 * (a - d);
        let r = half_diff.hypot(b);
        [mean - r, mean + r]
    }
    fn implied_transverse(s: &SymTensor<2>) -> f64 {
        -s.trace()
    }
}

impl Dimension<3> for Dim<3> {
    const NSYM: usize = 6;
    const NROT: usize = 3;
    const UNIT_BALL: f64 = 4.0 * PI / 3.0;
    const UNIT_SPHERE: f64 = 4.0 * PI;

    fn inverse(t: &Tensor<3>) -> Option<Tensor<3>> {
        t.try_inverse()
    }
    fn determinant(t: &Tensor<3>) -> f64 {
        t.determinant()
    }
    fn eigenvalues(s: &SymTensor<3>) -> [f64; 3] {
        let ev = s.as_tensor().symmetric_eigenvalues();
        let mut out = [ev[0], ev[1], ev[2]];
        out.sort_by(f64::total_cmp);
        out
    }
    fn implied_transverse(_s: &SymTensor<3>) -> f64 {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn unit_ball_matches_sphere_measure() {
        // V_D = S_D / D for the unit ball.
        assert_relative_eq!(Dim::<1>::UNIT_BALL, Dim::<1>::UNIT_SPHERE / 1.0);
        assert_relative_eq!(Dim::<2>::UNIT_BALL, Dim::<2>::UNIT_SPHERE / 2.0);
        assert_relative_eq!(Dim::<3>::UNIT_BALL, Dim::<3>::UNIT_SPHERE / 3.0);
    }

    #[test]
    fn one_d_j2_is_three_quarters_sxx_squared() {
        let mut s = SymTensor::<1>::zeros();
        s.set(0, 0, 2.0);
        assert_relative_eq!(Dim::<1>::j2(&s), 0.75 * 4.0);
    }

    /// Embed a D-dimensional deviator into 3-D with the implied components and compare J2.
    fn embed<const D: usize>(s: &SymTensor<D>) -> nalgebra::Matrix3<f64>
    where
        Dim<D>: Dimension<D>,
    {
        let mut m = nalgebra::Matrix3::zeros();
        for a in 0..D {
            for b in 0..D {
                m[(a, b)] = s.get(a, b);
            }
        }
        for k in D..3 {
            m[(k, k)] = Dim::<D>::implied_transverse(s);
        }
        m
    }

    proptest! {
        #[test]
        fn implied_components_make_the_3d_deviator_traceless(
            a in -1e3f64..1e3, b in -1e3f64..1e3, c in -1e3f64..1e3
        ) {
            let mut s2 = SymTensor::<2>::zeros();
            s2.set(0, 0, a); s2.set(1, 1, b); s2.set(0, 1, c);
            let m = embed(&s2);
            prop_assert!(m.trace().abs() <= 1e-12 * (a.abs() + b.abs() + 1.0));
            prop_assert!((0.5 * m.component_mul(&m).sum() - Dim::<2>::j2(&s2)).abs()
                <= 1e-12 * Dim::<2>::j2(&s2).max(1.0));
            let mut s1 = SymTensor::<1>::zeros();
            s1.set(0, 0, a);
            let m1 = embed(&s1);
            prop_assert!(m1.trace().abs() <= 1e-12 * (a.abs() + 1.0));
            prop_assert!((0.5 * m1.component_mul(&m1).sum() - Dim::<1>::j2(&s1)).abs()
                <= 1e-12 * Dim::<1>::j2(&s1).max(1.0));
        }

        #[test]
        fn eigenvalues_reconstruct_trace_and_determinant(
            a in -10f64..10.0, b in -10f64..10.0, c in -10f64..10.0,
            d in -10f64..10.0, e in -10f64..10.0, f in -10f64..10.0
        ) {
            let mut s = SymTensor::<3>::zeros();
            s.set(0, 0, a); s.set(1, 1, b); s.set(2, 2, c);
            s.set(0, 1, d); s.set(0, 2, e); s.set(1, 2, f);
            let ev = Dim::<3>::eigenvalues(&s);
            prop_assert!(ev[0] <= ev[1] && ev[1] <= ev[2]);
            prop_assert!((ev.iter().sum::<f64>() - s.trace()).abs() < 1e-9);
            prop_assert!((ev[0] * ev[1] * ev[2] - Dim::<3>::determinant(s.as_tensor())).abs() < 1e-6);
            let mut s2 = SymTensor::<2>::zeros();
            s2.set(0, 0, a); s2.set(1, 1, b); s2.set(0, 1, d);
            let ev2 = Dim::<2>::eigenvalues(&s2);
            prop_assert!((ev2[0] + ev2[1] - s2.trace()).abs() < 1e-9);
            prop_assert!((ev2[0] * ev2[1] - Dim::<2>::determinant(s2.as_tensor())).abs() < 1e-8);
        }
    }

    #[test]
    fn deviatoric_3d_keeps_plane_strain_consistent() {
        // D = diag(1, 0) in 2-D (plane strain: D_zz = 0). Its 3-D deviator has
        // in-plane trace 1 - 2/3 = 1/3 and zz component -1/3 = -(in-plane trace).
        let mut d = SymTensor::<2>::zeros();
        d.set(0, 0, 1.0);
        let dev = Dim::<2>::deviatoric_3d(&d);
        assert_relative_eq!(dev.trace(), 1.0 / 3.0, epsilon = 1e-15);
        assert_relative_eq!(
            Dim::<2>::implied_transverse(&dev),
            -1.0 / 3.0,
            epsilon = 1e-15
        );
    }
}

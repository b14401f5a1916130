use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A D-component vector (position, velocity, kernel gradient, ...).
pub type Vector<const D: usize> = SVector<f64, D>;

/// A general D×D tensor, e.g. the velocity gradient (∇v)_ab = ∂v_a/∂x_b (spec §0).
pub type Tensor<const D: usize> = SMatrix<f64, D, D>;

/// A symmetric D×D tensor (strain rate, deviatoric stress, smoothing tensor H).
///
/// Stored as a full matrix (9 floats in 3-D instead of 6): a packed Voigt vector would need
/// `generic_const_exprs`. Symmetry is enforced by every constructor and preserved by every
/// operation this type offers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct SymTensor<const D: usize>(Tensor<D>);

impl<const D: usize> Default for SymTensor<D> {
    fn default() -> Self {
        Self::zeros()
    }
}

impl<const D: usize> SymTensor<D> {
    /// The zero tensor.
    pub fn zeros() -> Self {
        Self(Tensor::<D>::zeros())
    }

    /// The identity.
    pub fn identity() -> Self {
        Self(Tensor::<D>::identity())
    }

    /// `s · I`.
    pub fn from_scalar(s: f64) -> Self {
        Self(Tensor::<D>::identity() * s)
    }

    /// The symmetric part ½(t + tᵀ) of an arbitrary tensor.
    pub fn symmetric_part(t: &Tensor<D>) -> Self {
        Self((t + t.transpose()) * 0.5)
    }

    /// Wrap a tensor that the caller guarantees is symmetric; returns `None` if it is not
    /// symmetric to within `tol` (absolute, per component).
    pub fn try_from_symmetric(t: Tensor<D>, tol: f64) -> Option<Self> {
        for a in 0..D {
            for b in (a + 1)..D {
                if (t[(a, b)] - t[(b, a)]).abs() > tol {
                    return None;
                }
            }
        }
        Some(Self::symmetric_part(&t))
    }

    /// The outer product a ⊗ a, which is symmetric.
    pub fn outer_self(a: &Vector<D>) -> Self {
        Self(a * a.transpose())
    }

    /// The underlying full matrix.
    pub fn as_tensor(&self) -> &Tensor<D> {
        &self.0
    }

    /// Consume and return the full matrix.
    pub fn into_tensor(self) -> Tensor<D> {
        self.0
    }

    /// Component (a, b).
    pub fn get(&self, a: usize, b: usize) -> f64 {
        self.0[(a, b)]
    }

    /// Set components (a, b) and (b, a) together.
    pub fn set(&mut self, a: usize, b: usize, value: f64) {
        self.0[(a, b)] = value;
        self.0[(b, a)] = value;
    }

    /// Trace of the stored D×D block (no implied out-of-plane component).
    pub fn trace(&self) -> f64 {
        self.0.trace()
    }

    /// Double contraction A:B = Σ_ab A_ab B_ab of the stored D×D blocks.
    pub fn double_dot(&self, other: &Self) -> f64 {
        self.0.component_mul(&other.0).sum()
    }

    /// True if every component is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|x| x.is_finite())
    }

    /// Maximum absolute component.
    pub fn max_abs(&self) -> f64 {
        self.0.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    }
}

impl<const D: usize> Add for SymTensor<D> {
    type Output = Self;
    fn add(self, rhs: Self) -> Self {
        Self(self.0 + rhs.0)
    }
}

impl<const D: usize> AddAssign for SymTensor<D> {
    fn add_assign(&mut self, rhs: Self) {
        self.0 += rhs.0;
    }
}

impl<const D: usize> Sub for SymTensor<D> {
    type Output = Self;
    fn sub(self, rhs: Self) -> Self {
        Self(self.0 - rhs.0)
    }
}

impl<const D: usize> SubAssign for SymTensor<D> {
    fn sub_assign(&mut self, rhs: Self) {
        self.0 -= rhs.0;
    }
}

impl<const D: usize> Mul<f64> for SymTensor<D> {
    type Output = Self;
    fn mul(self, rhs: f64) -> Self {
        Self(self.0 * rhs)
    }
}

impl<const D: usize> Neg for SymTensor<D> {
    type Output = Self;
    fn neg(self) -> Self {
        Self(-self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_part_is_symmetric() {
        let t = Tensor::<3>::from_fn(|a, b| (3 * a + b) as f64);
        let s = SymTensor::symmetric_part(&t);
        assert_eq!(s.as_tensor(), &s.as_tensor().transpose());
        assert_eq!(s.get(0, 1), 2.0);
    }

    #[test]
    fn try_from_symmetric_rejects_asymmetric() {
        let t = Tensor::<2>::new(1.0, 2.0, 3.0, 4.0);
        assert!(SymTensor::try_from_symmetric(t, 1e-12).is_none());
        let t = Tensor::<2>::new(1.0, 2.0, 2.0, 4.0);
        assert!(SymTensor::try_from_symmetric(t, 0.0).is_some());
    }

    #[test]
    fn set_keeps_symmetry() {
        let mut s = SymTensor::<3>::zeros();
        s.set(0, 2, 5.0);
        assert_eq!(s.get(2, 0), 5.0);
        assert_eq!(s.double_dot(&s), 50.0);
    }
}

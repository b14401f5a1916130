//! Run-time kernel choice: [`KernelKind`] itself implements [`Kernel`] by dispatching to the
//! analytic kernels. A scene names its kernel, and an application that matched on the kind to
//! monomorphise every driver would compile each formulation five times; the match here is
//! loop-invariant, so the branch predictor makes it free in a pair loop.

use crate::{CubicSpline, Kernel, KernelKind, QuinticSpline, WendlandC2, WendlandC4, WendlandC6};

macro_rules! dispatch {
    ($self:expr, $k:ident => $e:expr) => {
        match $self {
            KernelKind::WendlandC2 => {
                let $k = &WendlandC2;
                $e
            }
            KernelKind::WendlandC4 => {
                let $k = &WendlandC4;
                $e
            }
            KernelKind::WendlandC6 => {
                let $k = &WendlandC6;
                $e
            }
            KernelKind::CubicSpline => {
                let $k = &CubicSpline;
                $e
            }
            KernelKind::QuinticSpline => {
                let $k = &QuinticSpline;
                $e
            }
        }
    };
}

macro_rules! impl_dynamic {
    ($($d:literal),*) => {$(
        impl Kernel<$d> for KernelKind {
            fn name(&self) -> &'static str {
                KernelKind::name(*self)
            }
            fn extent(&self) -> f64 {
                KernelKind::extent(*self)
            }
            fn sigma(&self) -> f64 {
                dispatch!(self, k => Kernel::<$d>::sigma(k))
            }
            #[inline(always)]
            fn w(&self, q: f64) -> f64 {
                dispatch!(self, k => Kernel::<$d>::w(k, q))
            }
            #[inline(always)]
            fn dw_dq(&self, q: f64) -> f64 {
                dispatch!(self, k => Kernel::<$d>::dw_dq(k, q))
            }
            fn d2w_dq2(&self, q: f64) -> f64 {
                dispatch!(self, k => Kernel::<$d>::d2w_dq2(k, q))
            }
            #[inline(always)]
            fn w_dw(&self, q: f64) -> (f64, f64) {
                dispatch!(self, k => Kernel::<$d>::w_dw(k, q))
            }
        }
    )*};
}

impl_dynamic!(1, 2, 3);

#[cfg(test)]
mod tests {
    use super::*;

    fn check<K: Kernel<2>>(kind: KernelKind, k: &K) {
        assert_eq!(Kernel::<2>::name(&kind), k.name());
        for n in 0..=200 {
            let q = 3.1 * n as f64 / 200.0;
            let a = Kernel::<2>::w_dw(&kind, q);
            let b = k.w_dw(q);
            assert_eq!(
                (a.0.to_bits(), a.1.to_bits()),
                (b.0.to_bits(), b.1.to_bits())
            );
        }
    }

    #[test]
    fn dynamic_kernels_match_the_static_ones_bitwise() {
        // Written out per kind (not through the dispatch macro) so a swapped arm fails.
        check(KernelKind::WendlandC2, &WendlandC2);
        check(KernelKind::WendlandC4, &WendlandC4);
        check(KernelKind::WendlandC6, &WendlandC6);
        check(KernelKind::CubicSpline, &CubicSpline);
        check(KernelKind::QuinticSpline, &QuinticSpline);
        assert_eq!(
            Kernel::<3>::w(&KernelKind::WendlandC4, 0.3).to_bits(),
            Kernel::<3>::w(&WendlandC4, 0.3).to_bits()
        );
        assert_eq!(
            Kernel::<1>::sigma(&KernelKind::CubicSpline),
            Kernel::<1>::sigma(&CubicSpline)
        );
    }
}

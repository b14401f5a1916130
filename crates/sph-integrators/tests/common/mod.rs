//! Shared set-up for the integration tests.
#![allow(dead_code)]

use fsisph_hydro::{
    AnyViscosity, ClassicSph, LimitedMonaghanGingold, Material, Materials, MonaghanGingold,
    SphConfig,
};
use sph_eos::GammaLawGas;
use sph_kernels::KernelKind;
use std::sync::Arc;

/// One ideal-gas material.
pub fn gas(gamma: f64) -> Materials {
    let mut m = Materials::new();
    m.add(
        "gas",
        Material::fluid(Arc::new(GammaLawGas::new(gamma).unwrap())),
    )
    .unwrap();
    m
}

/// Classic SPH with Wendland C4 and the limited viscosity (c_l = 1, c_q = 2, the reference
/// scripts' shock-tube values).
pub fn sph<const D: usize>(n_per_h: f64) -> ClassicSph<D, KernelKind, AnyViscosity>
where
    sph_core::Dim<D>: sph_core::Dimension<D>,
    KernelKind: sph_kernels::Kernel<D>,
{
    sph_with(KernelKind::WendlandC4, n_per_h, 1.0, 2.0)
}

/// Classic SPH with a chosen kernel and limited-viscosity coefficients.
pub fn sph_with<const D: usize>(
    kernel: KernelKind,
    n_per_h: f64,
    c_l: f64,
    c_q: f64,
) -> ClassicSph<D, KernelKind, AnyViscosity>
where
    sph_core::Dim<D>: sph_core::Dimension<D>,
    KernelKind: sph_kernels::Kernel<D>,
{
    let mut cfg = SphConfig::default();
    cfg.smoothing.n_per_h = n_per_h;
    let q = AnyViscosity::Limited(LimitedMonaghanGingold::new(
        MonaghanGingold {
            c_l,
            c_q,
            balsara: false,
            epsilon2: 1e-2,
        },
        n_per_h,
    ));
    ClassicSph::new(kernel, q, cfg)
}

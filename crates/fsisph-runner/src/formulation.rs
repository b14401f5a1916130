//! The formulation chosen by name at run time, behind one boxed trait object.

use crate::RunError;
use fsisph_hydro::{
    AnyViscosity, ClassicSph, Formulation, LimitedMonaghanGingold, MonaghanGingold,
    SmoothingConfig, SphConfig,
};
use sph_core::{Dim, Dimension};
use sph_io::scene::{FormulationName, Scene, ViscosityKind};
use sph_kernels::{Kernel, KernelKind};

/// A formulation chosen at run time. `Box<dyn Formulation<D>>` implements the trait by
/// forwarding every method (fsisph-hydro); the dynamic call happens once per pass over the
/// particles, not per pair, and each dimension compiles the driver once instead of once per
/// formulation × kernel × viscosity.
pub type DynFormulation<const D: usize> = Box<dyn Formulation<D>>;

/// The scene's artificial viscosity (`[viscosity]`).
pub fn viscosity(scene: &Scene) -> AnyViscosity {
    let v = &scene.viscosity;
    let base = MonaghanGingold {
        c_l: v.c_l,
        c_q: v.c_q,
        balsara: v.balsara,
        epsilon2: v.epsilon2,
    };
    match v.kind {
        ViscosityKind::MonaghanGingold => AnyViscosity::MonaghanGingold(base),
        ViscosityKind::Limited => {
            AnyViscosity::Limited(LimitedMonaghanGingold::new(base, scene.kernel.n_per_h))
        }
    }
}

/// Build the formulation the scene names. This is the one place a new formulation is added:
/// "psph" and "fsisph" are routed here and report that they are not in this build yet.
pub fn build_formulation<const D: usize>(
    scene: &Scene,
    file: &str,
) -> Result<DynFormulation<D>, RunError>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    let smoothing = SmoothingConfig {
        n_per_h: scene.kernel.n_per_h,
        h_min: scene.kernel.h_min,
        h_max: scene.kernel.h_max,
    };
    match scene.scene.formulation {
        FormulationName::Sph => {
            let cfg = SphConfig {
                grad_h: scene.sph.grad_h,
                xsph: scene.sph.xsph,
                smoothing,
                ..SphConfig::default()
            };
            let sph = ClassicSph::<D, KernelKind, AnyViscosity>::new(
                scene.kernel.kind,
                viscosity(scene),
                cfg,
            );
            Ok(Box::new(sph))
        }
        name @ (FormulationName::Psph | FormulationName::Fsisph) => Err(RunError::Unavailable {
            file: file.to_string(),
            name: name.to_string(),
        }),
    }
}

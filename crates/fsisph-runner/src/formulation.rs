//! The formulation chosen by name at run time, behind one boxed trait object.

use crate::RunError;
use fsisph_hydro::{
    AnyViscosity, ClassicSph, Derivatives, DtVote, Formulation, HydroError, HydroSystem,
    LimitedMonaghanGingold, MonaghanGingold, SmoothingConfig, SphConfig, Thermo,
};
use sph_core::{Dim, Dimension, Vector};
use sph_io::scene::{FormulationName, Scene, ViscosityKind};
use sph_kernels::{Kernel, KernelKind};

/// A formulation chosen at run time. The dynamic call happens once per pass over the
/// particles (not per pair), so it costs nothing measurable, and each dimension compiles the
/// driver once instead of once per formulation × kernel × viscosity.
pub struct DynFormulation<const D: usize>(pub Box<dyn Formulation<D>>);

impl<const D: usize> Formulation<D> for DynFormulation<D> {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn kernel_extent(&self) -> f64 {
        self.0.kernel_extent()
    }
    fn pre_step(&mut self, sys: &HydroSystem<'_, D>, rho: &mut [f64]) -> Result<(), HydroError> {
        self.0.pre_step(sys, rho)
    }
    fn update_aux(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &mut Thermo,
    ) -> Result<(), HydroError> {
        self.0.update_aux(sys, thermo)
    }
    fn evaluate(
        &mut self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        out: &mut Derivatives<D>,
    ) -> Result<(), HydroError> {
        self.0.evaluate(sys, thermo, out)
    }
    fn compatible_dudt(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        v_half: &[Vector<D>],
        dudt0: &[f64],
        out: &mut [f64],
    ) {
        self.0.compatible_dudt(sys, thermo, v_half, dudt0, out)
    }
    fn save_state(&self) -> Vec<f64> {
        self.0.save_state()
    }
    fn restore_state(&mut self, data: &[f64]) -> Result<(), HydroError> {
        self.0.restore_state(data)
    }
    fn dt_vote(
        &self,
        sys: &HydroSystem<'_, D>,
        thermo: &Thermo,
        derivs: &Derivatives<D>,
        cfl: f64,
    ) -> DtVote {
        self.0.dt_vote(sys, thermo, derivs, cfl)
    }
}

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
            Ok(DynFormulation(Box::new(sph)))
        }
        name @ (FormulationName::Psph | FormulationName::Fsisph) => Err(RunError::Unavailable {
            file: file.to_string(),
            name: name.to_string(),
        }),
    }
}

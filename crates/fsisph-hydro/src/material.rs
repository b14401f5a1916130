use crate::error::HydroError;
use sph_core::{MaterialTable, Particles};
use sph_eos::EquationOfState;
use sph_strength::StrengthModel;
use std::sync::Arc;

/// How a material's density evolves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DensityUpdate {
    /// Kernel summation at the start of every step, continuity within the step (spec §4.1
    /// item 1 and §9 note 9). The default for gases.
    #[default]
    Summation,
    /// Continuity equation only, dρ/dt = −ρ ∇·v (stiff liquids and solids).
    Continuity,
}

/// A material: its equation of state, optional strength model and density update.
#[derive(Debug, Clone)]
pub struct Material {
    /// Equation of state, evaluated once per contiguous run of particles.
    pub eos: Arc<dyn EquationOfState>,
    /// Strength model; `None` (or a model whose `is_solid()` is false) for fluids.
    pub strength: Option<Arc<dyn StrengthModel>>,
    /// How the density evolves.
    pub density: DensityUpdate,
}

impl Material {
    /// A fluid with summation density.
    pub fn fluid(eos: Arc<dyn EquationOfState>) -> Self {
        Self {
            eos,
            strength: None,
            density: DensityUpdate::Summation,
        }
    }

    /// True if the material carries deviatoric stress.
    pub fn is_solid(&self) -> bool {
        self.strength.as_ref().is_some_and(|s| s.is_solid())
    }
}

/// The scene's materials.
pub type Materials = MaterialTable<Material>;

/// Pressure and sound speed for particles `0..p.len()` from each material's EOS, dispatched once
/// per contiguous run of one material (spec §8). A non-finite result is an error naming the
/// particle, so a simulation stops with a diagnostic instead of propagating NaN.
pub fn evaluate_eos<const D: usize>(
    particles: &Particles<D>,
    materials: &Materials,
    n: usize,
    pressure: &mut [f64],
    sound_speed: &mut [f64],
) -> Result<(), HydroError> {
    let rho = &particles.rho()[..n];
    let u = &particles.u()[..n];
    for (id, range) in particles.material_runs() {
        let range = range.start.min(n)..range.end.min(n);
        if range.is_empty() {
            continue;
        }
        let m = materials.get(id)?;
        m.eos.evaluate(
            &rho[range.clone()],
            &u[range.clone()],
            &mut pressure[range.clone()],
            &mut sound_speed[range.clone()],
        );
    }
    check_finite(particles, materials, "pressure", &pressure[..n])?;
    check_finite(particles, materials, "sound speed", &sound_speed[..n])
}

/// Error for the first non-finite entry of `values`.
pub fn check_finite<const D: usize>(
    particles: &Particles<D>,
    materials: &Materials,
    field: &'static str,
    values: &[f64],
) -> Result<(), HydroError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(HydroError::NonFinite {
            field,
            index: i,
            id: particles.id()[i],
            material: materials
                .name(particles.material()[i])
                .unwrap_or("?")
                .to_string(),
            value: values[i],
        }),
    }
}

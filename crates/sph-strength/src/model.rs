//! Strength models: shear modulus μ and yield strength Y as functions of the local state
//! (spec §6).

use crate::error::StrengthError;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The local state a strength model may depend on.
///
/// `damage` is the scalar damage D ∈ [0, 1] (spec §6 uses the largest eigenvalue of the
/// damage tensor); no damage model exists yet, so callers pass 0.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StrengthState {
    /// Mass density ρ.
    pub rho: f64,
    /// Specific internal energy u.
    pub u: f64,
    /// Pressure P from the equation of state.
    pub pressure: f64,
    /// Accumulated equivalent plastic strain ε_p.
    pub plastic_strain: f64,
    /// Scalar damage D ∈ [0, 1]; 0 until a damage model exists.
    pub damage: f64,
}

impl StrengthState {
    /// An undamaged, unstrained state at density `rho`, energy `u` and pressure `pressure`.
    pub fn new(rho: f64, u: f64, pressure: f64) -> Self {
        Self {
            rho,
            u,
            pressure,
            plastic_strain: 0.0,
            damage: 0.0,
        }
    }
}

/// Per-particle input slices for [`StrengthModel::evaluate`].
///
/// `plastic_strain` and `damage` are optional: `None` means 0 for every particle (fluids
/// and undamaged solids need not allocate them).
#[derive(Debug, Clone, Copy)]
pub struct StrengthInputs<'a> {
    /// Mass density ρ per particle.
    pub rho: &'a [f64],
    /// Specific internal energy u per particle.
    pub u: &'a [f64],
    /// Pressure P per particle.
    pub pressure: &'a [f64],
    /// Equivalent plastic strain per particle, or `None` for all zero.
    pub plastic_strain: Option<&'a [f64]>,
    /// Scalar damage per particle, or `None` for all zero.
    pub damage: Option<&'a [f64]>,
}

impl<'a> StrengthInputs<'a> {
    /// Inputs without plastic strain or damage (both taken as 0).
    pub fn new(rho: &'a [f64], u: &'a [f64], pressure: &'a [f64]) -> Self {
        Self {
            rho,
            u,
            pressure,
            plastic_strain: None,
            damage: None,
        }
    }

    /// Attach a plastic-strain slice.
    pub fn with_plastic_strain(mut self, plastic_strain: &'a [f64]) -> Self {
        self.plastic_strain = Some(plastic_strain);
        self
    }

    /// Attach a damage slice.
    pub fn with_damage(mut self, damage: &'a [f64]) -> Self {
        self.damage = Some(damage);
        self
    }

    /// Number of particles, after checking that every slice has the length of `rho`.
    pub fn len(&self) -> Result<usize, StrengthError> {
        let n = self.rho.len();
        check_len("u", n, self.u.len())?;
        check_len("pressure", n, self.pressure.len())?;
        if let Some(e) = self.plastic_strain {
            check_len("plastic_strain", n, e.len())?;
        }
        if let Some(d) = self.damage {
            check_len("damage", n, d.len())?;
        }
        Ok(n)
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.rho.is_empty()
    }

    /// The state of particle `i` (panics if `i` is out of bounds; call [`Self::len`] first).
    pub fn state(&self, i: usize) -> StrengthState {
        StrengthState {
            rho: self.rho[i],
            u: self.u[i],
            pressure: self.pressure[i],
            plastic_strain: self.plastic_strain.map_or(0.0, |e| e[i]),
            damage: self.damage.map_or(0.0, |d| d[i]),
        }
    }
}

pub(crate) fn check_len(
    field: &'static str,
    expected: usize,
    found: usize,
) -> Result<(), StrengthError> {
    if expected == found {
        Ok(())
    } else {
        Err(StrengthError::LengthMismatch {
            field,
            expected,
            found,
        })
    }
}

/// A strength model: the shear modulus μ and yield strength Y of a material as functions of
/// its state (paper §II: "a strength model characterizing the yield strength, and shear
/// modulus in terms of the state"; spec §6).
///
/// Implementations must return finite, non-negative μ and Y for any finite state.
///
/// ```
/// use sph_strength::{ElasticPlastic, NullStrength, StrengthInputs, StrengthModel, StrengthState};
///
/// let steel_like = ElasticPlastic::new(80e9, 0.5e9).unwrap();
/// let state = StrengthState::new(7800.0, 0.0, 1e5);
/// assert_eq!(steel_like.shear_modulus(&state), 80e9);
/// assert_eq!(steel_like.yield_strength(&state), 0.5e9);
/// assert!(steel_like.is_solid());
///
/// // Fluids have no strength; the hydro skips stress work entirely for them.
/// assert!(!NullStrength.is_solid());
///
/// // Batched form over particle slices.
/// let (rho, u, p) = ([7800.0; 3], [0.0; 3], [1e5; 3]);
/// let (mut mu, mut y) = ([0.0; 3], [0.0; 3]);
/// steel_like.evaluate(&StrengthInputs::new(&rho, &u, &p), &mut mu, &mut y).unwrap();
/// assert_eq!(mu, [80e9; 3]);
/// ```
pub trait StrengthModel: Send + Sync + std::fmt::Debug {
    /// Short name of the model ("none", "elastic-plastic").
    fn name(&self) -> &str;

    /// Shear modulus μ (Pa in SI) at the given state.
    fn shear_modulus(&self, s: &StrengthState) -> f64;

    /// Yield strength Y (Pa in SI) at the given state.
    fn yield_strength(&self, s: &StrengthState) -> f64;

    /// `false` for fluids: the hydro then skips all stress work and never allocates the
    /// stress fields.
    fn is_solid(&self) -> bool;

    /// Batched evaluation over particle slices: `mu[i]`, `y[i]` for the state of particle `i`.
    ///
    /// The default loops over [`StrengthModel::shear_modulus`] and
    /// [`StrengthModel::yield_strength`]. Errors if any slice length differs from
    /// `inputs.rho.len()`.
    fn evaluate(
        &self,
        inputs: &StrengthInputs<'_>,
        mu: &mut [f64],
        y: &mut [f64],
    ) -> Result<(), StrengthError> {
        let n = inputs.len()?;
        check_len("mu", n, mu.len())?;
        check_len("y", n, y.len())?;
        for (i, (mu_i, y_i)) in mu.iter_mut().zip(y.iter_mut()).enumerate() {
            let s = inputs.state(i);
            *mu_i = self.shear_modulus(&s);
            *y_i = self.yield_strength(&s);
        }
        Ok(())
    }
}

/// No strength (fluids): μ = Y = 0 (spec §6 "NullStrength").
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NullStrength;

impl StrengthModel for NullStrength {
    fn name(&self) -> &str {
        "none"
    }
    fn shear_modulus(&self, _s: &StrengthState) -> f64 {
        0.0
    }
    fn yield_strength(&self, _s: &StrengthState) -> f64 {
        0.0
    }
    fn is_solid(&self) -> bool {
        false
    }
    fn evaluate(
        &self,
        inputs: &StrengthInputs<'_>,
        mu: &mut [f64],
        y: &mut [f64],
    ) -> Result<(), StrengthError> {
        let n = inputs.len()?;
        check_len("mu", n, mu.len())?;
        check_len("y", n, y.len())?;
        mu.fill(0.0);
        y.fill(0.0);
        Ok(())
    }
}

/// Low-density cutoff of spec §6: if ρ/ρ0 < η_min the material has lost its strength
/// (μ = μ_D, Y = Y_D, with Spheral's defaults μ_D = Y_D = 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityCutoff {
    /// Reference density ρ0, > 0.
    pub reference_density: f64,
    /// Cutoff ratio η_min ∈ [0, 1]: strength is lost where ρ/ρ0 < η_min.
    pub eta_min: f64,
}

/// Elastic–perfectly-plastic strength with constant shear modulus μ0 and yield strength Y0
/// (von Mises yield; spec §6 "ConstantStrength(μ0, Y0, μD = 0, YD = 0)").
///
/// With damage D ∈ [0, 1] the moduli blend to the fully damaged values μ_D = Y_D = 0:
/// μ = (1 − D) μ0, Y = (1 − D) Y0 (spec §6). An optional [`DensityCutoff`] removes the
/// strength of strongly expanded material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticPlastic {
    shear_modulus: f64,
    yield_strength: f64,
    cutoff: Option<DensityCutoff>,
}

fn check_range(
    name: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), StrengthError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(StrengthError::InvalidParameter {
            name,
            value,
            allowed,
        })
    }
}

impl ElasticPlastic {
    /// Constant shear modulus `shear_modulus` ∈ [0, ∞) and yield strength
    /// `yield_strength` ∈ [0, ∞), both finite.
    pub fn new(shear_modulus: f64, yield_strength: f64) -> Result<Self, StrengthError> {
        check_range(
            "shear_modulus",
            shear_modulus,
            shear_modulus >= 0.0,
            "[0, inf)",
        )?;
        check_range(
            "yield_strength",
            yield_strength,
            yield_strength >= 0.0,
            "[0, inf)",
        )?;
        Ok(Self {
            shear_modulus,
            yield_strength,
            cutoff: None,
        })
    }

    /// Add the low-density cutoff of spec §6 (ρ0 ∈ (0, ∞), η_min ∈ [0, 1]).
    pub fn with_density_cutoff(
        mut self,
        reference_density: f64,
        eta_min: f64,
    ) -> Result<Self, StrengthError> {
        check_range(
            "reference_density",
            reference_density,
            reference_density > 0.0,
            "(0, inf)",
        )?;
        check_range("eta_min", eta_min, (0.0..=1.0).contains(&eta_min), "[0, 1]")?;
        self.cutoff = Some(DensityCutoff {
            reference_density,
            eta_min,
        });
        Ok(self)
    }

    /// The undamaged shear modulus μ0.
    pub fn mu0(&self) -> f64 {
        self.shear_modulus
    }

    /// The undamaged yield strength Y0.
    pub fn y0(&self) -> f64 {
        self.yield_strength
    }

    /// The low-density cutoff, if any.
    pub fn density_cutoff(&self) -> Option<DensityCutoff> {
        self.cutoff
    }

    /// Factor (1 − D) applied to μ0 and Y0, or 0 below the density cutoff.
    fn intact_fraction(&self, s: &StrengthState) -> f64 {
        if let Some(c) = self.cutoff
            && s.rho < c.eta_min * c.reference_density
        {
            return 0.0;
        }
        // Clamp so that a slightly out-of-range damage never gives negative moduli. No
        // damage model exists yet, so a NaN damage is read as intact rather than spreading
        // NaN into μ and Y.
        if s.damage.is_nan() {
            1.0
        } else {
            1.0 - s.damage.clamp(0.0, 1.0)
        }
    }
}

impl StrengthModel for ElasticPlastic {
    fn name(&self) -> &str {
        "elastic-plastic"
    }
    fn shear_modulus(&self, s: &StrengthState) -> f64 {
        self.intact_fraction(s) * self.shear_modulus
    }
    fn yield_strength(&self, s: &StrengthState) -> f64 {
        self.intact_fraction(s) * self.yield_strength
    }
    fn is_solid(&self) -> bool {
        true
    }
}

/// A library entry: constant-strength parameters of a named material with its source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LibraryMaterial {
    /// Name used in scene files.
    pub name: &'static str,
    /// Shear modulus μ0 in Pa.
    pub shear_modulus: f64,
    /// Yield strength Y0 in Pa.
    pub yield_strength: f64,
    /// Where the numbers come from.
    pub citation: &'static str,
}

/// Built-in constant-strength parameters (SI).
///
/// Source: Spheral `src/SolidMaterial/MaterialPropertiesLib.py` (stored there in CGS,
/// dyn/cm², converted ×0.1 to Pa), as quoted in the project's validation.md §9.2.
pub const LIBRARY: &[LibraryMaterial] = &[
    LibraryMaterial {
        name: "granite",
        shear_modulus: 25.0e9,
        yield_strength: 3.5e9,
        citation: "Spheral MaterialPropertiesLib.py (validation.md §9.2): mu0 = 25 GPa, Y0 = 3.5 GPa",
    },
    LibraryMaterial {
        name: "basalt",
        shear_modulus: 22.7e9,
        yield_strength: 3.5e9,
        citation: "Spheral MaterialPropertiesLib.py (validation.md §9.2): mu0 = 22.7 GPa, Y0 = 3.5 GPa",
    },
    LibraryMaterial {
        name: "aluminum",
        shear_modulus: 26.5e9,
        yield_strength: 1.0e9,
        citation: "Spheral MaterialPropertiesLib.py (validation.md §9.2): mu0 = 26.5 GPa, Y0 = 1.0 GPa",
    },
];

/// Look up a library material by name and build its elastic–perfectly-plastic model.
pub fn library(name: &str) -> Result<ElasticPlastic, StrengthError> {
    let entry =
        LIBRARY
            .iter()
            .find(|m| m.name == name)
            .ok_or_else(|| StrengthError::UnknownMaterial {
                name: name.to_owned(),
                known: LIBRARY
                    .iter()
                    .map(|m| m.name)
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
    ElasticPlastic::new(entry.shear_modulus, entry.yield_strength)
}

/// Serde-friendly description of a strength model, as written in a scene file.
///
/// ```toml
/// strength = { type = "none" }
/// strength = { type = "elastic-plastic", shear_modulus = 26.5e9, yield_strength = 1.0e9 }
/// strength = { type = "elastic-plastic", shear_modulus = 25e9, yield_strength = 3.5e9,
///              density_cutoff = { reference_density = 2680.0, eta_min = 0.5 } }
/// strength = { type = "library", material = "granite" }
/// ```
///
/// Values are validated by [`StrengthSpec::build`], not by deserialisation, so that the
/// error names the parameter and its allowed range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum StrengthSpec {
    /// No strength (fluid): [`NullStrength`]. A struct variant (with no fields) so that
    /// `deny_unknown_fields` also rejects stray keys here; serde ignores extra keys on unit
    /// variants of internally tagged enums.
    None {},
    /// [`ElasticPlastic`] with the given constants.
    ElasticPlastic {
        /// μ0 in Pa, ≥ 0.
        shear_modulus: f64,
        /// Y0 in Pa, ≥ 0.
        yield_strength: f64,
        /// Optional low-density cutoff (spec §6).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        density_cutoff: Option<DensityCutoff>,
    },
    /// An entry of [`LIBRARY`] by name.
    Library {
        /// Library material name, e.g. "granite".
        material: String,
    },
}

impl StrengthSpec {
    /// Validate the parameters and build the model.
    pub fn build(&self) -> Result<Arc<dyn StrengthModel>, StrengthError> {
        Ok(match self {
            StrengthSpec::None {} => Arc::new(NullStrength),
            StrengthSpec::ElasticPlastic {
                shear_modulus,
                yield_strength,
                density_cutoff,
            } => {
                let m = ElasticPlastic::new(*shear_modulus, *yield_strength)?;
                match density_cutoff {
                    Some(c) => Arc::new(m.with_density_cutoff(c.reference_density, c.eta_min)?),
                    None => Arc::new(m),
                }
            }
            StrengthSpec::Library { material } => Arc::new(library(material)?),
        })
    }
}

//! FSISPH options and the two named presets (spec "How this project uses this spec").

use super::interface::{ConditionKind, InterfaceMethod};
use crate::error::HydroError;
use crate::smoothing::SmoothingConfig;
use serde::{Deserialize, Serialize};

/// How the pair work is split between the two particles in the compatible energy update.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EnergyPartition {
    /// The paper's multiplicative factor f_ij (eq. 13 with the sign conventions of spec §0):
    /// u̇_i = Σ_j m_j f_ij e_i, f_ij = (v_ij·A_ij)/(e_i + e_j); where e_i + e_j vanishes
    /// (|e_i + e_j| ≤ 1e-6 (|e_i| + |e_j|)) the pair falls back to the defect split.
    PaperFij,
    /// The reference code's additive defect split (spec §1.7): u̇_i = Σ_j m_j (e_i + w_i δ_ij),
    /// δ_ij = v_ij·A_ij − e_i − e_j, w_i = |e_i|/(|e_i| + |e_j|).
    DefectSplit,
}

/// Density smoothing / stabilisation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DensityDiffusion {
    /// None.
    Off,
    /// Paper eq. 22, within a material: ρ̇_i −= C_d Σ m_j (ρ_j − ρ_i) c̄ h̄ r_ij·∇W̄/(ρ_j (r² + ε h̄²)).
    Conservative {
        /// C_d (paper 0.02).
        coefficient: f64,
    },
    /// The reference code's velocity-interface stabilisation (spec §1.5i): the interface
    /// velocity is shifted by coeff·c̄·clamp((P̃_j − P̃_i)/(K_i + K_j), ±¼) r̂_ij, coeff = C_ρ times
    /// an approach-speed factor within a material, 1 across materials (Modulus/None state)
    /// or 0 across (HLLC, which already has a pressure term).
    VelocityInterface {
        /// C_ρ (reference 0.1).
        coefficient: f64,
    },
}

/// Artificial-viscosity reduction across slip interfaces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscosityReduction {
    /// Full viscosity everywhere.
    Off,
    /// Paper eq. 27 as corrected in spec §1.12 item 11 (the 2021 code):
    /// Π ← Π max(n̂_i·v̂_ij, 0)·max(−n̂_j·v̂_ij, 0) with the outward normals of eq. 24.
    Normals,
    /// The reference code's smoothness-ramped reduction (spec §1.9):
    /// Π ← Π [(1 − σ) + σ (n̂_ij·v̂_ij)²], σ ramped by the interface smoothness.
    Ramped,
}

/// Which interface stress replaces σ_i, σ_j in eq. 8 for pairs of different materials.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InterfaceStress {
    /// The condition's density-averaged σ* (paper eq. 19 slip, eq. 21 no-slip).
    Averaged,
    /// Each side keeps its own stress (the reference code, spec §1.12 item 7).
    Own,
}

/// A material pair and its interface condition.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairCondition {
    /// The two material names (order irrelevant).
    pub materials: [String; 2],
    /// The condition between them.
    pub condition: ConditionKind,
}

/// Interface conditions per material pair.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterfaceConditions {
    /// Condition of every pair not listed.
    pub default: ConditionKind,
    /// Overrides.
    #[serde(default)]
    pub pairs: Vec<PairCondition>,
}

/// Every FSISPH option (paper §III); see [`FsisphConfig::paper`] and [`FsisphConfig::hllc`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FsisphConfig {
    /// Interface state method (paper eq. 16–17 or HLLC).
    pub interface_state: InterfaceMethod,
    /// Slip / no-slip per material pair.
    pub conditions: InterfaceConditions,
    /// Rebuild each particle's own tangential velocity at slip interfaces (paper eq. 18).
    /// `false` gives both particles the common v* = u* r̂ + w* (the reference code, where slip
    /// acts only through the viscosity reduction and the absence of shear stress).
    pub slip_reconstruction: bool,
    /// Interface stress.
    pub interface_stress: InterfaceStress,
    /// Drop the deviatoric stress across material interfaces (only pressure is transmitted).
    pub zero_interface_deviator: bool,
    /// Pressure floor applied to both sides of material interfaces (no tension transmitted
    /// below it; reference `interfacePmin` = 0).
    pub interface_pmin: f64,
    /// Compatible energy partition.
    pub energy_partition: EnergyPartition,
    /// Use the half-step velocity v + a Δt/2 (paper eq. 10) in continuity and the
    /// consistent work, computed from a first acceleration pass (the extra pass costs one
    /// pair loop). Δt is the last time-step vote of this formulation (or
    /// [`super::Fsisph::set_step_hint`]).
    pub half_step_velocity: bool,
    /// Density diffusion / stabilisation.
    pub density_diffusion: DensityDiffusion,
    /// C_u of the conservative energy diffusion (paper eq. 23), within a material; 0 = off.
    pub energy_diffusion: f64,
    /// Limit the diffusion signal speed for approaching pairs, c = max(min(c̄ + v_ij·r̂, c̄), 0)
    /// (reference code, spec §1.5l).
    pub diffusion_approach_limit: bool,
    /// Viscosity reduction across slip interfaces.
    pub viscosity_reduction: ViscosityReduction,
    /// Smoothing-length update.
    pub smoothing: SmoothingConfig,
    /// Keep each pair's pieces of the compatible-energy update (A_ij and both sides' affine
    /// coefficients of the partition, D + 4 numbers) from the evaluation instead of
    /// recomputing the pair (viscosity, interface state, diffusion) in the compatible pass:
    /// bitwise the same result, a quarter to a third less time per RK2 step (2-D 256²,
    /// 3-D 32³; docs/performance.md), for (D + 4)·8 bytes per computed pair (a pair inside
    /// a symmetric-pass chunk once): +1.3 KB per particle in 2-D, +3.0 KB in 3-D. On in both
    /// presets since 2026-12-19, as the reference code always keeps its pair accelerations;
    /// `false` for runs that must fit in less memory.
    #[serde(default)]
    pub pair_cache: bool,
    /// Linear correction of the kernel gradients (the reference code's
    /// `linearCorrectGradients`, spec §1.4; not in the paper): the momentum, continuity and
    /// consistent-work terms use Ĝ_i = M̃_i⁻ᵀ∇W_i with M̃_i = −Σ_j V_j r_ij ⊗ ∇W_i, which makes
    /// the continuity equation's velocity divergence exact for a linear velocity field on any
    /// particle arrangement (edges of a material, jittered lattices, varying h). The
    /// normals, the diffusion terms, the pressure gradient of the reconstruction and the
    /// strength model's velocity gradient keep the raw gradients (as the reference code's
    /// gradient passes do). Costs one extra pair loop per evaluation and D² numbers per
    /// particle. On in the `fsisph-hllc` preset (the reference code's default), off in
    /// `fsisph-paper` (the paper has no such correction). Figures recorded before 2026-12-18
    /// were made with it off in both (docs/fsisph.md).
    #[serde(default)]
    pub linear_correction: bool,
}

impl FsisphConfig {
    /// The paper's choices (`fsisph-paper`): modulus-weighted state with V|∇W| weights
    /// (eq. 16–17), slip everywhere with per-particle reconstruction (eq. 18–19), f_ij energy
    /// partition (eq. 13), half-step velocity (eq. 10), density and energy diffusion
    /// C_d = 0.02 (eq. 22–23), viscosity reduced by the normals (eq. 27 corrected).
    pub fn paper() -> Self {
        Self {
            interface_state: InterfaceMethod::Modulus {
                volume_gradient_weights: true,
            },
            conditions: InterfaceConditions::default(),
            slip_reconstruction: true,
            interface_stress: InterfaceStress::Averaged,
            zero_interface_deviator: true,
            interface_pmin: 0.0,
            energy_partition: EnergyPartition::PaperFij,
            half_step_velocity: true,
            density_diffusion: DensityDiffusion::Conservative { coefficient: 0.02 },
            energy_diffusion: 0.02,
            diffusion_approach_limit: false,
            viscosity_reduction: ViscosityReduction::Normals,
            smoothing: SmoothingConfig::default(),
            pair_cache: true,
            linear_correction: false,
        }
    }

    /// The reference code's current choices (`fsisph-hllc`): HLLC state, common interface
    /// velocity, own stresses floored at 0, defect split, velocity-interface stabilisation
    /// C_ρ = 0.1, energy diffusion C_u = 0.1 with the approach limit, ramped viscosity
    /// reduction at slide surfaces (all material pairs), linearly corrected kernel gradients
    /// (since 2026-12-18).
    pub fn hllc() -> Self {
        Self {
            interface_state: InterfaceMethod::Hllc,
            conditions: InterfaceConditions::default(),
            slip_reconstruction: false,
            interface_stress: InterfaceStress::Own,
            zero_interface_deviator: true,
            interface_pmin: 0.0,
            energy_partition: EnergyPartition::DefectSplit,
            half_step_velocity: false,
            density_diffusion: DensityDiffusion::VelocityInterface { coefficient: 0.1 },
            energy_diffusion: 0.1,
            diffusion_approach_limit: true,
            viscosity_reduction: ViscosityReduction::Ramped,
            smoothing: SmoothingConfig::default(),
            pair_cache: true,
            linear_correction: true,
        }
    }

    /// A preset by name: `fsisph-paper` or `fsisph-hllc`.
    pub fn preset(name: &str) -> Result<Self, HydroError> {
        match name {
            "fsisph-paper" => Ok(Self::paper()),
            "fsisph-hllc" => Ok(Self::hllc()),
            _ => Err(HydroError::UnsupportedMaterial {
                formulation: "fsisph",
                material: name.to_string(),
                reason: "unknown preset; allowed: fsisph-paper, fsisph-hllc".into(),
            }),
        }
    }

    /// Check the coefficients.
    pub fn validate(&self) -> Result<(), HydroError> {
        let range = |key, v: f64, ok: bool, allowed| {
            if ok && v.is_finite() {
                Ok(())
            } else {
                Err(HydroError::OutOfRange {
                    key,
                    value: v,
                    allowed,
                })
            }
        };
        match self.density_diffusion {
            DensityDiffusion::Off => {}
            DensityDiffusion::Conservative { coefficient } => range(
                "density_diffusion.coefficient",
                coefficient,
                (0.0..=1.0).contains(&coefficient),
                "[0, 1]",
            )?,
            DensityDiffusion::VelocityInterface { coefficient } => range(
                "density_diffusion.coefficient",
                coefficient,
                (0.0..=1.0).contains(&coefficient),
                "[0, 1]",
            )?,
        }
        range(
            "energy_diffusion",
            self.energy_diffusion,
            (0.0..=1.0).contains(&self.energy_diffusion),
            "[0, 1]",
        )?;
        range(
            "interface_pmin",
            self.interface_pmin,
            !self.interface_pmin.is_nan(),
            "a finite pressure",
        )?;
        range(
            "smoothing.n_per_h",
            self.smoothing.n_per_h,
            self.smoothing.n_per_h > 0.0,
            "(0, inf)",
        )
    }
}

impl Default for FsisphConfig {
    /// The paper preset.
    fn default() -> Self {
        Self::paper()
    }
}

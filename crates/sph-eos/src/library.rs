//! Material library with cited parameter sets, all in SI units.
//!
//! Unit conversion from the reference code's CGS tables (spec §8, validation §9.2):
//! dyn/cm² × 0.1 = Pa, erg/g × 10⁻⁴ = J/kg, g/cm³ × 1000 = kg/m³, cm/s × 0.01 = m/s.
//! Tillotson sets are `Melosh 1989 via Spheral MaterialPropertiesLib.py` unless stated;
//! where Spheral and SWIFT (`tillotson.h`) differ, each constant says which one it took.

use crate::error::EosError;
use crate::fluid::{GammaLawGas, StiffenedGas};
use crate::solid::{DEFAULT_ETA_MAX, DEFAULT_ETA_MIN, GruneisenParams, MieGruneisen};
use crate::tillotson::{Tillotson, TillotsonParams};

/// Air as an ideal diatomic gas, γ = 1.4 (paper §D and the Sembian et al. 2016 setup).
pub const AIR_GAMMA: f64 = 1.4;

/// Air: [`GammaLawGas`] with γ = [`AIR_GAMMA`].
pub fn air() -> GammaLawGas {
    GammaLawGas::new(AIR_GAMMA).expect("library constant is valid")
}

/// Water as a stiffened gas, γ = 6.2, P0 = 0.343 GPa: the paper's shock–water-column setup
/// (eq. 28), taken from Sembian et al. 2016 / Xiang & Wang 2017.
pub const WATER_STIFFENED: (f64, f64) = (6.2, 3.43e8);

/// Water for the 1-D water–gas shock tube of the reference code's `Sod-planar-1d-WaterGas.py`
/// (spec §8): γ = 4.4, P0 = 6.6e8 Pa.
pub const WATER_STIFFENED_SOD: (f64, f64) = (4.4, 6.6e8);

/// Stiffened-gas water of the paper ([`WATER_STIFFENED`]).
pub fn water_stiffened() -> StiffenedGas {
    StiffenedGas::new(WATER_STIFFENED.0, WATER_STIFFENED.1).expect("library constant is valid")
}

/// Library materials for [`StiffenedGas`]: `"water"` ([`WATER_STIFFENED`]) and `"water-sod"`
/// ([`WATER_STIFFENED_SOD`]).
pub fn stiffened_gas(name: &str) -> Result<(f64, f64), EosError> {
    match name {
        "water" => Ok(WATER_STIFFENED),
        "water-sod" => Ok(WATER_STIFFENED_SOD),
        _ => Err(EosError::UnknownMaterial {
            eos: StiffenedGas::NAME.into(),
            name: name.into(),
            known: vec!["water".into(), "water-sod".into()],
        }),
    }
}

/// Library materials for [`GammaLawGas`]: `"air"` (γ = 1.4).
pub fn gamma_law(name: &str) -> Result<f64, EosError> {
    match name {
        "air" => Ok(AIR_GAMMA),
        _ => Err(EosError::UnknownMaterial {
            eos: GammaLawGas::NAME.into(),
            name: name.into(),
            known: vec!["air".into()],
        }),
    }
}

/// Granite, Melosh 1989 via Spheral `MaterialPropertiesLib.py`; SWIFT's set is identical.
/// CGS: ρ0 2.680, A = B = 1.8e11, ε0 1.6e11, ε_iv 3.5e10, ε_cv 1.8e11.
pub const TILLOTSON_GRANITE: TillotsonParams = TillotsonParams {
    rho0: 2680.0,
    a: 0.5,
    b: 1.3,
    big_a: 1.8e10,
    big_b: 1.8e10,
    alpha: 5.0,
    beta: 5.0,
    eps0: 1.6e7,
    eps_iv: 3.5e6,
    eps_cv: 1.8e7,
};

/// Basalt, Melosh 1989 via Spheral `MaterialPropertiesLib.py` (ρ0 = 2900 kg/m³). SWIFT uses
/// ρ0 = 2700 with otherwise identical constants; Spheral's value is taken because Spheral is
/// this project's reference code, so scenes compared against it use the same material.
pub const TILLOTSON_BASALT: TillotsonParams = TillotsonParams {
    rho0: 2900.0,
    a: 0.5,
    b: 1.5,
    big_a: 2.67e10,
    big_b: 2.67e10,
    alpha: 5.0,
    beta: 5.0,
    eps0: 4.87e8,
    eps_iv: 4.72e6,
    eps_cv: 1.82e7,
};

/// Iron, Spheral's "iron melosh89" entry (Melosh 1989): ρ0 7800, ε_iv 2.4e6, ε_cv 8.67e6.
/// SWIFT's iron is the same set, so two independent codes agree on it; Spheral's other entry
/// "iron 130pt" (ρ0 7860, ε_iv 1.42e6, ε_cv 8.45e6) is not used.
pub const TILLOTSON_IRON: TillotsonParams = TillotsonParams {
    rho0: 7800.0,
    a: 0.5,
    b: 1.5,
    big_a: 1.28e11,
    big_b: 1.05e11,
    alpha: 5.0,
    beta: 5.0,
    eps0: 9.5e6,
    eps_iv: 2.4e6,
    eps_cv: 8.67e6,
};

/// Aluminum, Spheral's "aluminum melosh89" values (Melosh 1989): ε_iv 3.0e6, ε_cv 1.39e7
/// J/kg (Spheral's plain "aluminum" entry has 2.7e6 and 1.41e7). Not in SWIFT.
pub const TILLOTSON_ALUMINUM: TillotsonParams = TillotsonParams {
    rho0: 2700.0,
    a: 0.5,
    b: 1.63,
    big_a: 7.52e10,
    big_b: 6.5e10,
    alpha: 5.0,
    beta: 5.0,
    eps0: 5.0e6,
    eps_iv: 3.0e6,
    eps_cv: 1.39e7,
};

/// Water, Melosh 1989 via Spheral `MaterialPropertiesLib.py`; SWIFT's set is identical.
/// (SWIFT additionally ramps the cold pressure to 0 below η = 0.925; not done here.)
pub const TILLOTSON_WATER: TillotsonParams = TillotsonParams {
    rho0: 998.0,
    a: 0.7,
    b: 0.15,
    big_a: 2.18e9,
    big_b: 1.325e10,
    alpha: 10.0,
    beta: 5.0,
    eps0: 7.0e6,
    eps_iv: 4.19e5,
    eps_cv: 2.69e6,
};

/// Ice, Spheral's "ice melosh89" entry (Melosh 1989), which is also SWIFT's ice: ρ0 1293,
/// A 1.07e10, B 6.5e10. Chosen over Spheral's "pure ice" ([`TILLOTSON_PURE_ICE`]) because
/// two codes agree on it; note its ρ0 is well above the 917 kg/m³ of real ice.
pub const TILLOTSON_ICE: TillotsonParams = TillotsonParams {
    rho0: 1293.0,
    a: 0.3,
    b: 0.1,
    big_a: 1.07e10,
    big_b: 6.5e10,
    alpha: 10.0,
    beta: 5.0,
    eps0: 1.0e7,
    eps_iv: 7.73e5,
    eps_cv: 3.04e6,
};

/// "pure ice" of Spheral `MaterialPropertiesLib.py` (ρ0 917, A 9.47e9, B 1.33e10), for
/// scenes that need the physical density of ice.
pub const TILLOTSON_PURE_ICE: TillotsonParams = TillotsonParams {
    rho0: 917.0,
    a: 0.3,
    b: 0.1,
    big_a: 9.47e9,
    big_b: 1.33e10,
    alpha: 10.0,
    beta: 5.0,
    eps0: 1.0e7,
    eps_iv: 7.73e5,
    eps_cv: 3.04e6,
};

/// Library names for [`tillotson_params`], in table order.
pub const TILLOTSON_MATERIALS: [&str; 7] = [
    "granite", "basalt", "iron", "aluminum", "water", "ice", "pure-ice",
];

/// Tillotson parameters by library name (see [`TILLOTSON_MATERIALS`]).
pub fn tillotson_params(name: &str) -> Result<TillotsonParams, EosError> {
    Ok(match name {
        "granite" => TILLOTSON_GRANITE,
        "basalt" => TILLOTSON_BASALT,
        "iron" => TILLOTSON_IRON,
        "aluminum" => TILLOTSON_ALUMINUM,
        "water" => TILLOTSON_WATER,
        "ice" => TILLOTSON_ICE,
        "pure-ice" => TILLOTSON_PURE_ICE,
        _ => {
            return Err(EosError::UnknownMaterial {
                eos: Tillotson::NAME.into(),
                name: name.into(),
                known: TILLOTSON_MATERIALS.iter().map(|s| s.to_string()).collect(),
            });
        }
    })
}

/// Tillotson EOS of a library material with the default η bounds
/// ([`DEFAULT_ETA_MIN`], [`DEFAULT_ETA_MAX`]).
pub fn tillotson(name: &str) -> Result<Tillotson, EosError> {
    Tillotson::new(tillotson_params(name)?, DEFAULT_ETA_MIN, DEFAULT_ETA_MAX)
}

/// Aluminum, Steinberg-form Mie–Grüneisen (Steinberg 1996 tables via Spheral
/// `MaterialPropertiesLib.py`, spec §8). CGS: ρ0 2.7 g/cm³, C0 0.5386e6 cm/s, S1 1.339,
/// γ0 1.97, b 0.48 → SI ρ0 2700 kg/m³, C0 5386 m/s.
pub const GRUNEISEN_ALUMINUM: GruneisenParams = GruneisenParams {
    rho0: 2700.0,
    c0: 5386.0,
    s1: 1.339,
    s2: 0.0,
    s3: 0.0,
    gamma0: 1.97,
    b: 0.48,
};

/// Steel, Steinberg-form Mie–Grüneisen (same source as [`GRUNEISEN_ALUMINUM`]). CGS: ρ0 7.9,
/// C0 0.457e6 cm/s, S1 1.49, γ0 1.93, b 0.5 → SI ρ0 7900 kg/m³, C0 4570 m/s.
pub const GRUNEISEN_STEEL: GruneisenParams = GruneisenParams {
    rho0: 7900.0,
    c0: 4570.0,
    s1: 1.49,
    s2: 0.0,
    s3: 0.0,
    gamma0: 1.93,
    b: 0.5,
};

/// Library names for [`gruneisen_params`].
pub const GRUNEISEN_MATERIALS: [&str; 2] = ["aluminum", "steel"];

/// Mie–Grüneisen parameters by library name (see [`GRUNEISEN_MATERIALS`]).
pub fn gruneisen_params(name: &str) -> Result<GruneisenParams, EosError> {
    match name {
        "aluminum" => Ok(GRUNEISEN_ALUMINUM),
        "steel" => Ok(GRUNEISEN_STEEL),
        _ => Err(EosError::UnknownMaterial {
            eos: MieGruneisen::NAME.into(),
            name: name.into(),
            known: GRUNEISEN_MATERIALS.iter().map(|s| s.to_string()).collect(),
        }),
    }
}

/// Mie–Grüneisen aluminum with the default η bounds (η_max then capped, see
/// [`MieGruneisen`]).
pub fn gruneisen_aluminum() -> MieGruneisen {
    MieGruneisen::new(GRUNEISEN_ALUMINUM, DEFAULT_ETA_MIN, DEFAULT_ETA_MAX)
        .expect("library constant is valid")
}

/// Mie–Grüneisen steel with the default η bounds.
pub fn gruneisen_steel() -> MieGruneisen {
    MieGruneisen::new(GRUNEISEN_STEEL, DEFAULT_ETA_MIN, DEFAULT_ETA_MAX)
        .expect("library constant is valid")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent check of the CGS → SI conversion against spec §8's CGS table.
    #[test]
    fn tillotson_si_values_match_the_cgs_table() {
        // (name, rho0 g/cc, A dyn/cm², B dyn/cm², eps0, eps_iv, eps_cv erg/g)
        let cgs = [
            (
                "granite", 2.680, 1.80e11, 1.80e11, 1.60e11, 3.50e10, 1.80e11,
            ),
            ("basalt", 2.900, 2.67e11, 2.67e11, 4.87e12, 4.72e10, 1.82e11),
            ("iron", 7.800, 1.28e12, 1.05e12, 9.50e10, 2.40e10, 8.67e10),
            (
                "aluminum", 2.700, 7.52e11, 6.50e11, 5.00e10, 3.00e10, 1.39e11,
            ),
            ("water", 0.998, 2.18e10, 13.25e10, 7.00e10, 4.19e9, 2.69e10),
            ("ice", 1.293, 10.7e10, 65.0e10, 10.0e10, 7.73e9, 3.04e10),
            (
                "pure-ice", 0.917, 9.47e10, 1.33e11, 1.00e11, 7.73e9, 3.04e10,
            ),
        ];
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        for (name, rho, a, b, e0, eiv, ecv) in cgs {
            let p = tillotson_params(name).unwrap();
            assert!(close(p.rho0, rho * 1000.0), "{name} rho0");
            assert!(close(p.big_a, a * 0.1), "{name} A");
            assert!(close(p.big_b, b * 0.1), "{name} B");
            assert!(close(p.eps0, e0 * 1e-4), "{name} eps0");
            assert!(close(p.eps_iv, eiv * 1e-4), "{name} eps_iv");
            assert!(close(p.eps_cv, ecv * 1e-4), "{name} eps_cv");
            // Every library set builds.
            tillotson(name).unwrap();
        }
        assert!(tillotson_params("unobtainium").is_err());
    }

    #[test]
    fn gruneisen_si_values_match_the_cgs_table() {
        let al = gruneisen_params("aluminum").unwrap();
        assert_eq!((al.rho0, al.c0), (2.7 * 1000.0, 0.5386e6 * 0.01));
        let st = gruneisen_params("steel").unwrap();
        assert_eq!((st.rho0, st.c0), (7.9 * 1000.0, 0.457e6 * 0.01));
    }
}

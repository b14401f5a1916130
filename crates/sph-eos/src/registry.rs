//! Name → constructor registry, so scene files can name an EOS and its parameters.

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::EosError;
use crate::fluid::{GammaLawGas, Isothermal, Polytropic, StiffenedGas};
use crate::library;
use crate::limits::{Limited, PressureLimits};
use crate::solid::{DEFAULT_ETA_MAX, DEFAULT_ETA_MIN, GruneisenParams, MieGruneisen, Murnaghan};
use crate::tillotson::{Tillotson, TillotsonParams};
use crate::traits::EquationOfState;

/// A constructor: builds an EOS from its parameter table (without the `type` key and the
/// reserved limit keys, see [`EosRegistry::build`]).
pub type EosConstructor =
    Arc<dyn Fn(&toml::Table) -> Result<Box<dyn EquationOfState>, EosError> + Send + Sync>;

/// Signature of the built-in constructors.
type BuiltinFn = fn(&toml::Table) -> Result<Box<dyn EquationOfState>, EosError>;

/// Keys handled by the registry itself for every EOS type: `type`, and the pressure limits
/// `p_min`, `p_max`, `limit_mode` (`"floor"` or `"zero"`), which wrap the result in
/// [`Limited`]. Constructors never see them.
pub const RESERVED_KEYS: [&str; 4] = ["type", "p_min", "p_max", "limit_mode"];

/// Registry of EOS constructors by name.
///
/// ```
/// use sph_eos::{EosRegistry, EquationOfState};
///
/// let reg = EosRegistry::with_builtins();
/// let spec: toml::Table = toml::from_str(r#"type = "tillotson"
/// material = "granite""#).unwrap();
/// let granite = reg.build(&spec).unwrap();
/// assert_eq!(granite.reference_density(), Some(2680.0));
/// // Unknown types list the registered ones.
/// let bad: toml::Table = toml::from_str(r#"type = "tilotson""#).unwrap();
/// let msg = reg.build(&bad).unwrap_err().to_string();
/// assert!(msg.contains("tilotson") && msg.contains("stiffened-gas"));
/// ```
#[derive(Clone, Default)]
pub struct EosRegistry {
    ctors: BTreeMap<String, EosConstructor>,
}

impl std::fmt::Debug for EosRegistry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EosRegistry")
            .field("names", &self.names().collect::<Vec<_>>())
            .finish()
    }
}

impl EosRegistry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// A registry with the built-in EOS: `gamma-law`, `stiffened-gas`, `tillotson`,
    /// `gruneisen`, `murnaghan`, `polytropic`, `isothermal` (keys: see [`BUILTIN_KEYS`]).
    pub fn with_builtins() -> Self {
        let mut r = Self::new();
        let builtins: [(&str, BuiltinFn); 7] = [
            (GammaLawGas::NAME, build_gamma_law),
            (StiffenedGas::NAME, build_stiffened),
            (Tillotson::NAME, build_tillotson),
            (MieGruneisen::NAME, build_gruneisen),
            (Murnaghan::NAME, build_murnaghan),
            (Polytropic::NAME, build_polytropic),
            (Isothermal::NAME, build_isothermal),
        ];
        for (name, f) in builtins {
            r.ctors.insert(name.to_string(), Arc::new(f));
        }
        r
    }

    /// Register `ctor` under `name`; errors if the name is taken (names are global in a scene).
    pub fn register<F>(&mut self, name: &str, ctor: F) -> Result<(), EosError>
    where
        F: Fn(&toml::Table) -> Result<Box<dyn EquationOfState>, EosError> + Send + Sync + 'static,
    {
        if self.ctors.contains_key(name) {
            return Err(EosError::AlreadyRegistered(name.to_string()));
        }
        self.ctors.insert(name.to_string(), Arc::new(ctor));
        Ok(())
    }

    /// Registered names, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.ctors.keys().map(String::as_str)
    }

    /// Whether `name` is registered.
    pub fn contains(&self, name: &str) -> bool {
        self.ctors.contains_key(name)
    }

    fn known(&self) -> Vec<String> {
        self.ctors.keys().cloned().collect()
    }

    /// Build from a table holding `type` and the parameters, e.g.
    /// `{ type = "stiffened-gas", gamma = 6.2, p0 = 3.43e8, p_min = 0.0 }`.
    pub fn build(&self, table: &toml::Table) -> Result<Box<dyn EquationOfState>, EosError> {
        let kind = match table.get("type") {
            Some(toml::Value::String(s)) => s.clone(),
            _ => {
                return Err(EosError::MissingType {
                    known: self.known(),
                });
            }
        };
        let mut params = table.clone();
        params.remove("type");
        self.build_named(&kind, &params)
    }

    /// Build from an [`EosSpec`].
    pub fn build_spec(&self, spec: &EosSpec) -> Result<Box<dyn EquationOfState>, EosError> {
        self.build_named(&spec.kind, &spec.params)
    }

    /// Build type `kind` from `params` (which may contain the limit keys but not `type`).
    pub fn build_named(
        &self,
        kind: &str,
        params: &toml::Table,
    ) -> Result<Box<dyn EquationOfState>, EosError> {
        let ctor = self.ctors.get(kind).ok_or_else(|| EosError::UnknownType {
            name: kind.to_string(),
            known: self.known(),
        })?;
        let mut params = params.clone();
        let mut limit_keys = toml::Table::new();
        for (key, rename) in [("p_min", "min"), ("p_max", "max"), ("limit_mode", "mode")] {
            if let Some(v) = params.remove(key) {
                limit_keys.insert(rename.to_string(), v);
            }
        }
        let eos = ctor(&params)?;
        if limit_keys.is_empty() {
            return Ok(eos);
        }
        let limits: PressureLimits = from_table(kind, &limit_keys).map_err(rename_limit_keys)?;
        Ok(Box::new(Limited::new(eos, limits)?))
    }
}

fn rename_limit_keys(e: EosError) -> EosError {
    match e {
        EosError::Config { eos, message } => EosError::Config {
            eos,
            message: format!("in the pressure limits (p_min, p_max, limit_mode): {message}"),
        },
        other => other,
    }
}

/// An EOS as a scene file writes it: `type` plus the parameters, e.g.
/// `eos = { type = "tillotson", material = "basalt", p_min = -1e9 }`.
///
/// It only holds the table; [`EosRegistry::build_spec`] checks it, so a scene loader can
/// parse scenes that name third-party EOS before they are registered.
///
/// ```
/// use sph_eos::{EosRegistry, EosSpec, EquationOfState};
///
/// #[derive(serde::Deserialize)]
/// struct Material { name: String, eos: EosSpec }
///
/// let m: Material = toml::from_str(r#"
/// name = "water"
/// eos = { type = "stiffened-gas", material = "water", p_min = 0.0 }
/// "#).unwrap();
/// let eos = EosRegistry::with_builtins().build_spec(&m.eos).unwrap();
/// assert_eq!(eos.name(), "stiffened-gas");
/// assert_eq!(eos.pressure(1000.0, 0.0), 0.0); // floored
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EosSpec {
    /// Registered type name.
    #[serde(rename = "type")]
    pub kind: String,
    /// Every other key.
    #[serde(flatten)]
    pub params: toml::Table,
}

impl EosSpec {
    /// A spec of type `kind` with no parameters.
    pub fn new(kind: impl Into<String>) -> Self {
        Self {
            kind: kind.into(),
            params: toml::Table::new(),
        }
    }

    /// Add a parameter (builder style).
    pub fn with(mut self, key: &str, value: impl Into<toml::Value>) -> Self {
        self.params.insert(key.to_string(), value.into());
        self
    }
}

/// Deserialize a parameter struct from a table, naming `eos` in the error.
///
/// Third-party constructors use this with a `#[serde(deny_unknown_fields)]` struct so that
/// misspelt keys are errors that list the allowed keys.
pub fn from_table<T: DeserializeOwned>(eos: &str, table: &toml::Table) -> Result<T, EosError> {
    toml::Value::Table(table.clone())
        .try_into()
        .map_err(|e: toml::de::Error| EosError::Config {
            eos: eos.to_string(),
            message: e.message().trim().to_string(),
        })
}

/// Accepted keys of each built-in type (besides the [`RESERVED_KEYS`]).
pub const BUILTIN_KEYS: [(&str, &[&str]); 7] = [
    ("gamma-law", &["material", "gamma"]),
    ("stiffened-gas", &["material", "gamma", "p0"]),
    (
        "tillotson",
        &[
            "material", "rho0", "a", "b", "A", "B", "alpha", "beta", "eps0", "eps_iv", "eps_cv",
            "eta_min", "eta_max",
        ],
    ),
    (
        "gruneisen",
        &[
            "material", "rho0", "c0", "s1", "s2", "s3", "gamma0", "b", "eta_min", "eta_max",
        ],
    ),
    ("murnaghan", &["rho0", "k", "n", "eta_min", "eta_max"]),
    ("polytropic", &["k", "n"]),
    ("isothermal", &["k"]),
];

fn missing(eos: &str, key: &str, materials: &[&str]) -> EosError {
    EosError::MissingParameter {
        eos: eos.into(),
        key: key.into(),
        materials: materials.iter().map(|s| s.to_string()).collect(),
    }
}

/// `explicit`, else the library value, else a missing-parameter error.
fn pick(
    eos: &str,
    key: &str,
    explicit: Option<f64>,
    lib: Option<f64>,
    mats: &[&str],
) -> Result<f64, EosError> {
    explicit.or(lib).ok_or_else(|| missing(eos, key, mats))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GammaLawToml {
    material: Option<String>,
    gamma: Option<f64>,
}

fn build_gamma_law(t: &toml::Table) -> Result<Box<dyn EquationOfState>, EosError> {
    let n = GammaLawGas::NAME;
    let s: GammaLawToml = from_table(n, t)?;
    let lib = s.material.as_deref().map(library::gamma_law).transpose()?;
    Ok(Box::new(GammaLawGas::new(pick(
        n,
        "gamma",
        s.gamma,
        lib,
        &["air"],
    )?)?))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StiffenedToml {
    material: Option<String>,
    gamma: Option<f64>,
    p0: Option<f64>,
}

fn build_stiffened(t: &toml::Table) -> Result<Box<dyn EquationOfState>, EosError> {
    let n = StiffenedGas::NAME;
    let s: StiffenedToml = from_table(n, t)?;
    let lib = s
        .material
        .as_deref()
        .map(library::stiffened_gas)
        .transpose()?;
    let mats = ["water", "water-sod"];
    Ok(Box::new(StiffenedGas::new(
        pick(n, "gamma", s.gamma, lib.map(|l| l.0), &mats)?,
        pick(n, "p0", s.p0, lib.map(|l| l.1), &mats)?,
    )?))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TillotsonToml {
    material: Option<String>,
    rho0: Option<f64>,
    a: Option<f64>,
    b: Option<f64>,
    #[serde(rename = "A")]
    big_a: Option<f64>,
    #[serde(rename = "B")]
    big_b: Option<f64>,
    alpha: Option<f64>,
    beta: Option<f64>,
    eps0: Option<f64>,
    eps_iv: Option<f64>,
    eps_cv: Option<f64>,
    eta_min: Option<f64>,
    eta_max: Option<f64>,
}

fn build_tillotson(t: &toml::Table) -> Result<Box<dyn EquationOfState>, EosError> {
    let n = Tillotson::NAME;
    let s: TillotsonToml = from_table(n, t)?;
    let lib = s
        .material
        .as_deref()
        .map(library::tillotson_params)
        .transpose()?;
    let m = &library::TILLOTSON_MATERIALS;
    let p = TillotsonParams {
        rho0: pick(n, "rho0", s.rho0, lib.map(|l| l.rho0), m)?,
        a: pick(n, "a", s.a, lib.map(|l| l.a), m)?,
        b: pick(n, "b", s.b, lib.map(|l| l.b), m)?,
        big_a: pick(n, "A", s.big_a, lib.map(|l| l.big_a), m)?,
        big_b: pick(n, "B", s.big_b, lib.map(|l| l.big_b), m)?,
        alpha: pick(n, "alpha", s.alpha, lib.map(|l| l.alpha), m)?,
        beta: pick(n, "beta", s.beta, lib.map(|l| l.beta), m)?,
        eps0: pick(n, "eps0", s.eps0, lib.map(|l| l.eps0), m)?,
        eps_iv: pick(n, "eps_iv", s.eps_iv, lib.map(|l| l.eps_iv), m)?,
        eps_cv: pick(n, "eps_cv", s.eps_cv, lib.map(|l| l.eps_cv), m)?,
    };
    Ok(Box::new(Tillotson::new(
        p,
        s.eta_min.unwrap_or(DEFAULT_ETA_MIN),
        s.eta_max.unwrap_or(DEFAULT_ETA_MAX),
    )?))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GruneisenToml {
    material: Option<String>,
    rho0: Option<f64>,
    c0: Option<f64>,
    s1: Option<f64>,
    s2: Option<f64>,
    s3: Option<f64>,
    gamma0: Option<f64>,
    b: Option<f64>,
    eta_min: Option<f64>,
    eta_max: Option<f64>,
}

fn build_gruneisen(t: &toml::Table) -> Result<Box<dyn EquationOfState>, EosError> {
    let n = MieGruneisen::NAME;
    let s: GruneisenToml = from_table(n, t)?;
    let lib = s
        .material
        .as_deref()
        .map(library::gruneisen_params)
        .transpose()?;
    let m = &library::GRUNEISEN_MATERIALS;
    // S2, S3 default to 0 (a linear Us–up Hugoniot) when neither given nor from the library.
    let p = GruneisenParams {
        rho0: pick(n, "rho0", s.rho0, lib.map(|l| l.rho0), m)?,
        c0: pick(n, "c0", s.c0, lib.map(|l| l.c0), m)?,
        s1: pick(n, "s1", s.s1, lib.map(|l| l.s1), m)?,
        s2: s.s2.or(lib.map(|l| l.s2)).unwrap_or(0.0),
        s3: s.s3.or(lib.map(|l| l.s3)).unwrap_or(0.0),
        gamma0: pick(n, "gamma0", s.gamma0, lib.map(|l| l.gamma0), m)?,
        b: pick(n, "b", s.b, lib.map(|l| l.b), m)?,
    };
    Ok(Box::new(MieGruneisen::new(
        p,
        s.eta_min.unwrap_or(DEFAULT_ETA_MIN),
        s.eta_max.unwrap_or(DEFAULT_ETA_MAX),
    )?))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MurnaghanToml {
    rho0: f64,
    k: f64,
    n: f64,
    eta_min: Option<f64>,
    eta_max: Option<f64>,
}

fn build_murnaghan(t: &toml::Table) -> Result<Box<dyn EquationOfState>, EosError> {
    let s: MurnaghanToml = from_table(Murnaghan::NAME, t)?;
    Ok(Box::new(Murnaghan::new(
        s.rho0,
        s.k,
        s.n,
        s.eta_min.unwrap_or(DEFAULT_ETA_MIN),
        s.eta_max.unwrap_or(DEFAULT_ETA_MAX),
    )?))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PolytropicToml {
    k: f64,
    n: f64,
}

fn build_polytropic(t: &toml::Table) -> Result<Box<dyn EquationOfState>, EosError> {
    let s: PolytropicToml = from_table(Polytropic::NAME, t)?;
    Ok(Box::new(Polytropic::new(s.k, s.n)?))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct IsothermalToml {
    k: f64,
}

fn build_isothermal(t: &toml::Table) -> Result<Box<dyn EquationOfState>, EosError> {
    let s: IsothermalToml = from_table(Isothermal::NAME, t)?;
    Ok(Box::new(Isothermal::new(s.k)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(s: &str) -> toml::Table {
        toml::from_str(s).unwrap()
    }

    #[test]
    fn builtins_build_from_tables() {
        let r = EosRegistry::with_builtins();
        let w = r
            .build(&table("type = \"stiffened-gas\"\ngamma = 6.2\np0 = 3.43e8"))
            .unwrap();
        assert_eq!(w.pressure(1000.0, 1.0), 5.2 * 1000.0 - 6.2 * 3.43e8);
        let g = r
            .build(&table("type = \"gamma-law\"\ngamma = 5\n"))
            .unwrap();
        assert_eq!(g.ideal_gamma(), Some(5.0)); // TOML integer accepted as f64
        let t = r
            .build(&table(
                "type = \"tillotson\"\nmaterial = \"iron\"\nB = 1e11",
            ))
            .unwrap();
        assert_eq!(t.reference_density(), Some(7800.0));
        let m = r
            .build(&table(
                "type = \"murnaghan\"\nrho0 = 1000.0\nk = 2.2e9\nn = 7.0",
            ))
            .unwrap();
        assert_eq!(m.pressure(1000.0, 0.0), 0.0);
        for (kind, _) in BUILTIN_KEYS {
            assert!(r.contains(kind), "{kind}");
        }
        assert_eq!(r.names().count(), BUILTIN_KEYS.len());
    }

    #[test]
    fn errors_name_type_key_and_range() {
        let r = EosRegistry::with_builtins();
        let e = r
            .build(&table("type = \"stiffened-gas\"\ngama = 6.2\np0 = 1.0"))
            .unwrap_err();
        let s = e.to_string();
        assert!(
            s.starts_with("stiffened-gas:") && s.contains("gama") && s.contains("gamma"),
            "{s}"
        );
        let e = r
            .build(&table("type = \"stiffened-gas\"\ngamma = 0.9\np0 = 1.0"))
            .unwrap_err();
        assert!(e.to_string().contains("gamma > 1"), "{e}");
        let e = r
            .build(&table("type = \"tillotson\"\nmaterial = \"cheese\""))
            .unwrap_err();
        assert!(e.to_string().contains("granite"), "{e}");
        let e = r
            .build(&table("type = \"tillotson\"\nrho0 = 1.0"))
            .unwrap_err();
        assert!(
            matches!(e, EosError::MissingParameter { ref key, .. } if key == "a"),
            "{e}"
        );
        let e = r.build(&table("gamma = 1.4")).unwrap_err();
        assert!(matches!(e, EosError::MissingType { .. }));
        let e = r.build(&table(
            "type = \"gamma-law\"\ngamma = 1.4\np_min = 1.0\np_max = 0.0",
        ));
        assert!(e.unwrap_err().to_string().contains("p_max"));
        let e = r
            .build(&table(
                "type = \"gamma-law\"\ngamma = 1.4\nlimit_mode = \"clip\"",
            ))
            .unwrap_err();
        assert!(e.to_string().contains("floor"), "{e}");
    }

    #[test]
    fn limits_keys_wrap_any_type() {
        let r = EosRegistry::with_builtins();
        let e = r
            .build(&table(
                "type = \"isothermal\"\nk = 1.0\np_max = 2.0\nlimit_mode = \"zero\"",
            ))
            .unwrap();
        assert_eq!(e.pressure(5.0, 0.0), 2.0);
        assert_eq!(e.dp_drho(5.0, 0.0), 0.0);
    }

    #[test]
    fn register_rejects_duplicates() {
        let mut r = EosRegistry::with_builtins();
        let e = r
            .register("tillotson", |_| Ok(Box::new(library::air())))
            .unwrap_err();
        assert_eq!(e, EosError::AlreadyRegistered("tillotson".into()));
        r.register("my-air", |_| Ok(Box::new(library::air())))
            .unwrap();
        assert!(r.contains("my-air"));
    }

    #[test]
    fn spec_roundtrips_through_toml() {
        let s = EosSpec::new("tillotson")
            .with("material", "basalt")
            .with("p_min", -1e9);
        let text = toml::to_string(&s).unwrap();
        let back: EosSpec = toml::from_str(&text).unwrap();
        assert_eq!(back, s);
        let eos = EosRegistry::with_builtins().build_spec(&back).unwrap();
        assert_eq!(eos.reference_density(), Some(2900.0));
    }
}

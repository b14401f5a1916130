//! Scene files: the TOML description of a run (docs/scenes.md).
//!
//! A scene is parsed in three stages, each with errors a user can act on:
//!
//! 1. **Syntax and schema**: TOML → [`Scene`] with `deny_unknown_fields` everywhere, so a
//!    misspelt key is an error listing the accepted ones. The error names the file, the line
//!    and the key path (`regions.1.rho`), recovered from toml's byte span.
//! 2. **Overrides** (`--set key=value`): applied to the parsed [`toml::Table`] *before* the
//!    schema stage, so an override is checked exactly like the file ([`apply_overrides`]).
//! 3. **Physics validation** ([`Scene::validate`]): every out-of-range value at once (γ > 1,
//!    CFL in (0, 1], densities > 0, materials that exist, vector lengths = `dim`, ...).
//!
//! ```
//! use sph_io::scene::{Scene, SceneSource};
//! let text = r#"
//! [scene]
//! name = "tube"
//! dim = 1
//! end_time = 0.1
//! [[materials]]
//! name = "gas"
//! eos = { type = "gamma-law", gamma = 1.4 }
//! [[regions]]
//! material = "gas"
//! shape = { type = "box", lo = [0.0], hi = [1.0] }
//! n = [100]
//! rho = 1.0
//! pressure = 1.0
//! "#;
//! let src = SceneSource::new("tube.toml", text, vec!["regions.0.rho=2.0".into()]);
//! let scene: Scene = src.parse().unwrap();
//! assert_eq!(scene.regions[0].rho, 2.0);
//! // A bad value is reported with the key and the allowed range.
//! let bad = SceneSource::new("tube.toml", text, vec!["regions.0.rho=-1".into()]);
//! let msg = bad.parse().unwrap_err().to_string();
//! assert!(msg.contains("regions.0.rho") && msg.contains("(0, inf)"), "{msg}");
//! ```

mod overrides;
mod validate;

pub use overrides::{apply_override, apply_overrides, parse_override_value};

use serde::{Deserialize, Serialize};
use sph_eos::EosSpec;
use sph_kernels::KernelKind;
use sph_strength::StrengthSpec;
use std::fmt;
use std::path::Path;
use thiserror::Error;

/// One physics problem found by [`Scene::validate`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Issue {
    /// Dotted key path, e.g. `regions.0.rho`.
    pub key: String,
    /// What is wrong, with the allowed range.
    pub message: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` {}", self.key, self.message)
    }
}

/// Errors of loading a scene. Every variant displays as one line naming the file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Read {
        /// The file.
        file: String,
        /// The OS error.
        message: String,
    },
    /// Malformed TOML or a schema violation (unknown key, wrong type, missing key).
    #[error("{file}:{line}: `{key}`: {message}")]
    Parse {
        /// The file.
        file: String,
        /// 1-based line (0 when the error has no position).
        line: usize,
        /// Dotted key path (best effort from the position; the table when the key is unknown).
        key: String,
        /// toml's message (which lists the accepted keys or variants).
        message: String,
    },
    /// A `--set key=value` override is malformed or names a path the scene does not have.
    #[error("{file}: --set `{set}`: {message}")]
    Override {
        /// The file.
        file: String,
        /// The override as given.
        set: String,
        /// What is wrong.
        message: String,
    },
    /// The scene parsed but its physics is invalid; lists every problem.
    #[error("{file}: {} invalid value{}: {}", .issues.len(), if .issues.len() == 1 { "" } else { "s" },
        .issues.iter().map(|i| i.to_string()).collect::<Vec<_>>().join("; "))]
    Invalid {
        /// The file.
        file: String,
        /// The problems.
        issues: Vec<Issue>,
    },
}

/// A scene's text, file name and overrides: everything needed to rebuild the same [`Scene`]
/// (checkpoints carry it so that a resumed run builds the same simulation).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SceneSource {
    /// File name used in messages.
    pub file: String,
    /// The TOML text.
    pub text: String,
    /// `key=value` overrides in the order given.
    pub overrides: Vec<String>,
}

impl SceneSource {
    /// A source from its parts.
    pub fn new(file: impl Into<String>, text: impl Into<String>, overrides: Vec<String>) -> Self {
        Self {
            file: file.into(),
            text: text.into(),
            overrides,
        }
    }

    /// Read a scene file.
    pub fn read(path: impl AsRef<Path>, overrides: Vec<String>) -> Result<Self, SceneError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Read {
            file: file.clone(),
            message: e.to_string(),
        })?;
        Ok(Self::new(file, text, overrides))
    }

    /// Parse, apply the overrides, deserialise and validate.
    pub fn parse(&self) -> Result<Scene, SceneError> {
        let scene = self.parse_unvalidated()?;
        scene.validate().map_err(|issues| SceneError::Invalid {
            file: self.file.clone(),
            issues,
        })?;
        Ok(scene)
    }

    /// Parse, apply the overrides and deserialise, without [`Scene::validate`].
    pub fn parse_unvalidated(&self) -> Result<Scene, SceneError> {
        // Deserialising from the text keeps toml's spans, so errors get line numbers.
        let direct = toml::from_str::<Scene>(&self.text)
            .map_err(|e| parse_error(&self.file, &self.text, &e));
        if self.overrides.is_empty() {
            return direct;
        }
        let mut table: toml::Table =
            toml::from_str(&self.text).map_err(|e| parse_error(&self.file, &self.text, &e))?;
        apply_overrides(&mut table, &self.overrides).map_err(|(set, message)| {
            SceneError::Override {
                file: self.file.clone(),
                set,
                message,
            }
        })?;
        match Scene::deserialize(table) {
            Ok(s) => Ok(s),
            Err(e) => {
                // The file alone was fine: the error came from an override. Name them.
                direct?;
                Err(SceneError::Override {
                    file: self.file.clone(),
                    set: self.overrides.join(" "),
                    message: one_line(e.message()),
                })
            }
        }
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Convert toml's error into [`SceneError::Parse`] with a line number and key path.
fn parse_error(file: &str, text: &str, e: &toml::de::Error) -> SceneError {
    let (line, key) = match e.span() {
        Some(span) => locate(text, span.start, span.end),
        None => (0, String::new()),
    };
    SceneError::Parse {
        file: file.to_string(),
        line,
        key,
        message: one_line(e.message()),
    }
}

fn is_key_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-'
}

/// Line number (1-based) of byte `start`, and the dotted key path there: the enclosing
/// `[table]`/`[[array]]` header (with the array index), the key before `=` on the line and,
/// inside an inline table, the outer key.
fn locate(text: &str, start: usize, end: usize) -> (usize, String) {
    let start = start.min(text.len());
    let end = end.clamp(start, text.len());
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_no = text[..start].matches('\n').count() + 1;
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let line = &text[line_start..line_end];
    let col = start - line_start;

    // Header: the last `[...]` line above; count earlier identical `[[...]]` for the index.
    let mut path = Vec::<String>::new();
    let above = &text[..line_start];
    let header_line = |l: &str| {
        let t = l.trim();
        t.starts_with('[') && !t.starts_with("[ ") && t.contains(']') && !t.contains('=')
    };
    let own_header = header_line(line);
    if let Some(h) = above
        .lines()
        .rev()
        .find(|l| header_line(l))
        .filter(|_| !own_header)
    {
        let t = h.trim();
        if let Some(name) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let name = name.trim();
            let count = above
                .lines()
                .filter(|l| {
                    l.trim()
                        .strip_prefix("[[")
                        .and_then(|r| r.split("]]").next())
                        .map(str::trim)
                        == Some(name)
                })
                .count();
            path.push(format!("{name}.{}", count.saturating_sub(1)));
        } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            path.push(name.trim().to_string());
        }
    }
    if own_header {
        let t = line.trim().trim_start_matches('[').trim_end_matches(']');
        path.push(t.trim().to_string());
        return (line_no, path.join("."));
    }
    let spanned = &text[start..end];
    let spanned_is_key = !spanned.is_empty()
        && spanned.chars().all(is_key_char)
        && line[(col + spanned.len()).min(line.len())..]
            .trim_start()
            .starts_with('=');
    // The first key of the line (outer key of an inline table).
    let first_key = line
        .split('=')
        .next()
        .map(|k| k.trim().to_string())
        .filter(|k| !k.is_empty() && k.chars().all(|c| is_key_char(c) || c == '.'));
    let before = &line[..col.min(line.len())];
    let inner_key = if spanned_is_key {
        Some(spanned.to_string())
    } else {
        before.rfind('=').and_then(|eq| {
            let k: String = before[..eq]
                .trim_end()
                .chars()
                .rev()
                .take_while(|c| is_key_char(*c))
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect();
            (!k.is_empty()).then_some(k)
        })
    };
    let in_inline = first_key.is_some()
        && line
            .find('=')
            .is_some_and(|eq| eq < col && line[eq..col.min(line.len())].contains('{'));
    if in_inline {
        if let Some(k) = &first_key {
            path.push(k.clone());
        }
        if let Some(k) = inner_key.filter(|k| Some(k) != first_key.as_ref()) {
            path.push(k);
        }
    } else if let Some(k) = inner_key.or(first_key) {
        path.push(k);
    }
    (line_no, path.join("."))
}

/// Which hydro formulation a scene runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FormulationName {
    /// Classic SPH (spec §3.1).
    #[default]
    Sph,
    /// Pressure–energy SPH (Hopkins 2013).
    Psph,
    /// FSISPH (Pearl, Raskin & Owen).
    Fsisph,
}

impl FormulationName {
    /// The name used in scene files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            FormulationName::Sph => "sph",
            FormulationName::Psph => "psph",
            FormulationName::Fsisph => "fsisph",
        }
    }
}

impl fmt::Display for FormulationName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A whole scene file (docs/scenes.md lists every key, default and range).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// `[scene]`: name, dimension, end time, formulation.
    pub scene: SceneInfo,
    /// `[domain]`: bounding box and periodicity (default: open, unbounded).
    #[serde(default)]
    pub domain: DomainSpec,
    /// `[kernel]`.
    #[serde(default)]
    pub kernel: KernelSpec,
    /// `[viscosity]`.
    #[serde(default)]
    pub viscosity: ViscositySpec,
    /// `[sph]`: options of the SPH formulations.
    #[serde(default)]
    pub sph: SphSpec,
    /// `[fsisph]`: the FSISPH preset and any option overrides (used when the formulation is
    /// `fsisph`).
    #[serde(default)]
    pub fsisph: FsisphSpec,
    /// `[integrator]`.
    #[serde(default)]
    pub integrator: IntegratorSpec,
    /// `[[materials]]`.
    #[serde(default)]
    pub materials: Vec<MaterialSpec>,
    /// `[[regions]]`: where the particles are; an earlier region wins where regions overlap.
    #[serde(default)]
    pub regions: Vec<RegionSpec>,
    /// `[[boundaries]]`.
    #[serde(default)]
    pub boundaries: Vec<BoundarySpec>,
    /// `[gravity]`.
    #[serde(default)]
    pub gravity: Option<GravitySpec>,
    /// `[[sources]]`: initial energy deposits.
    #[serde(default)]
    pub sources: Vec<SourceSpec>,
    /// `[output]`.
    #[serde(default)]
    pub output: OutputSpec,
    /// `[setup]`: one of the built-in 2-D problems (paper §IV), which then provides the
    /// particles, the domain, the boundaries and gravity (so `[[regions]]`, `[domain]`,
    /// `[[boundaries]]` and `[gravity]` must be absent) and the problem's diagnostics.
    #[serde(default)]
    pub setup: Option<SetupSpec>,
    /// `[exact]`: the exact solution to compare with.
    #[serde(default)]
    pub exact: Option<ExactSpec>,
}

/// `[scene]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneInfo {
    /// Short name (default output directory `out/<name>`).
    pub name: String,
    /// One-line description (`fsisph scenes` lists it).
    #[serde(default)]
    pub description: String,
    /// Spatial dimension, 1, 2 or 3.
    pub dim: usize,
    /// Simulated end time (> 0).
    pub end_time: f64,
    /// Hydro formulation (default `sph`).
    #[serde(default)]
    pub formulation: FormulationName,
}

/// `[domain]`: a box with optional periodicity per axis.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    /// Lower corner (length `dim`).
    pub lo: Option<Vec<f64>>,
    /// Upper corner (length `dim`).
    pub hi: Option<Vec<f64>>,
    /// Periodic axes (length `dim`; default all false).
    pub periodic: Option<Vec<bool>>,
}

/// `[kernel]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KernelSpec {
    /// Kernel (default `wendland-c4`).
    #[serde(rename = "type", default)]
    pub kind: KernelKind,
    /// Particles per smoothing length h/Δx (default 4).
    #[serde(default = "d_n_per_h")]
    pub n_per_h: f64,
    /// Smallest allowed h (default 1e-30).
    #[serde(default = "d_h_min")]
    pub h_min: f64,
    /// Largest allowed h (default 1e30).
    #[serde(default = "d_h_max")]
    pub h_max: f64,
}

fn d_n_per_h() -> f64 {
    4.0
}
fn d_h_min() -> f64 {
    1e-30
}
fn d_h_max() -> f64 {
    1e30
}

impl Default for KernelSpec {
    fn default() -> Self {
        Self {
            kind: KernelKind::default(),
            n_per_h: d_n_per_h(),
            h_min: d_h_min(),
            h_max: d_h_max(),
        }
    }
}

/// Which artificial viscosity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscosityKind {
    /// Limited Monaghan–Gingold (velocity reconstruction, spec §2.2).
    #[default]
    Limited,
    /// Plain Monaghan–Gingold (spec §2.1).
    MonaghanGingold,
}

/// `[viscosity]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViscositySpec {
    /// Variant (default `limited`).
    #[serde(rename = "type", default)]
    pub kind: ViscosityKind,
    /// Linear coefficient (default 1).
    #[serde(default = "d_one")]
    pub c_l: f64,
    /// Quadratic coefficient (default 2).
    #[serde(default = "d_two")]
    pub c_q: f64,
    /// Balsara shear switch (default false).
    #[serde(default)]
    pub balsara: bool,
    /// ε² (default 1e-2).
    #[serde(default = "d_eps2")]
    pub epsilon2: f64,
}

fn d_one() -> f64 {
    1.0
}
fn d_two() -> f64 {
    2.0
}
fn d_eps2() -> f64 {
    1e-2
}
fn d_true() -> bool {
    true
}

impl Default for ViscositySpec {
    fn default() -> Self {
        Self {
            kind: ViscosityKind::default(),
            c_l: 1.0,
            c_q: 2.0,
            balsara: false,
            epsilon2: 1e-2,
        }
    }
}

/// `[sph]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphSpec {
    /// Grad-h correction (default true).
    #[serde(default = "d_true")]
    pub grad_h: bool,
    /// XSPH coefficient in [0, 1] (default 0 = off).
    #[serde(default)]
    pub xsph: f64,
    /// Form of the summation density of classic SPH and PSPH (default `scatter`, the
    /// reference code's; FSISPH always sums with its own h).
    #[serde(default)]
    pub density_sum: DensitySumSpec,
    /// Keep per-pair values of the evaluation for the compatible-energy pass of classic SPH
    /// and PSPH (bitwise the same run, less work, 8·(1 or D) bytes per pair). Unset: each
    /// formulation's default (on for SPH since 2026-12-20 and for PSPH since 2026-12-19).
    /// FSISPH's is `fsisph.options.pair_cache` (on in its presets).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pair_cache: Option<bool>,
    /// Classic SPH only: count other-material neighbours in the density sum with the
    /// particle's own mass (the reference code's multi-material choice; default false, the
    /// textbook sum).
    #[serde(default)]
    pub own_mass_across_materials: bool,
}

/// `[sph] density_sum`: which smoothing length weighs a neighbour in the density sum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DensitySumSpec {
    /// ρ_i = m_i W(0, h_i) + Σ_j m_j W(r_ij, h_j) (the reference code's SPH and PSPH form).
    #[default]
    Scatter,
    /// ρ_i = Σ_j m_j W(r_ij, h_i) (textbook gather form).
    Gather,
}

impl Default for SphSpec {
    fn default() -> Self {
        Self {
            grad_h: true,
            xsph: 0.0,
            density_sum: DensitySumSpec::Scatter,
            pair_cache: None,
            own_mass_across_materials: false,
        }
    }
}

/// `[fsisph]`: a named preset (`fsisph-hllc`, the reference code's current choices, default;
/// or `fsisph-paper`, the paper's) and an optional `options` table whose keys override the
/// preset's (the option names of `fsisph_hydro::FsisphConfig`, e.g.
/// `options = { energy_partition = "paper-fij" }`); unknown option keys are errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FsisphSpec {
    /// Preset name.
    #[serde(default = "d_fsisph_preset")]
    pub preset: String,
    /// Overrides of the preset's options.
    #[serde(default)]
    pub options: toml::Table,
}

fn d_fsisph_preset() -> String {
    "fsisph-hllc".to_string()
}

impl Default for FsisphSpec {
    fn default() -> Self {
        Self {
            preset: d_fsisph_preset(),
            options: toml::Table::new(),
        }
    }
}

/// Integrator kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorName {
    /// Predictor–corrector midpoint RK2.
    #[default]
    Rk2,
    /// Leapfrog kick–drift–kick.
    LeapfrogKdk,
}

/// `[integrator]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSpec {
    /// Integrator (default `rk2`).
    #[serde(default)]
    pub kind: IntegratorName,
    /// CFL factor in (0, 1] (default 0.25).
    #[serde(default = "d_cfl")]
    pub cfl: f64,
    /// Largest step-to-step growth of Δt, ≥ 1 (default 2).
    #[serde(default = "d_two")]
    pub dt_growth: f64,
    /// Smallest allowed Δt, ≥ 0 (default 0).
    #[serde(default)]
    pub dt_min: f64,
    /// Largest allowed Δt (default unlimited).
    #[serde(default)]
    pub dt_max: Option<f64>,
    /// Cap of the first step (default unlimited).
    #[serde(default)]
    pub dt_initial: Option<f64>,
    /// Compatible energy update (default true).
    #[serde(default = "d_true")]
    pub compatible_energy: bool,
    /// Verlet skin as a fraction of the support radius, ≥ 0 (default 0.1).
    #[serde(default = "d_skin")]
    pub skin_fraction: f64,
    /// Stop when a particle's u < −this × the largest specific energy, ≥ 0 (default 1e-3).
    #[serde(default = "d_neg_u")]
    pub negative_energy_tolerance: f64,
    /// How often a rejected step (negative u, non-finite or non-positive state) is retried
    /// with Δt halved before the run stops, in [0, 50] (default 0; the reference code's
    /// controller uses 10).
    #[serde(default)]
    pub step_retries: u32,
    /// Mid-step time-step check: reject and retry a step whose own evaluation votes less
    /// than this fraction of its Δt, in [0, 1] (default 0: off; the reference's
    /// `allowDtCheck` uses 0.5).
    #[serde(default)]
    pub dt_check_fraction: f64,
}

fn d_neg_u() -> f64 {
    1e-3
}

fn d_cfl() -> f64 {
    0.25
}
fn d_skin() -> f64 {
    0.1
}

impl Default for IntegratorSpec {
    fn default() -> Self {
        Self {
            kind: IntegratorName::default(),
            cfl: d_cfl(),
            dt_growth: 2.0,
            dt_min: 0.0,
            dt_max: None,
            dt_initial: None,
            compatible_energy: true,
            skin_fraction: d_skin(),
            negative_energy_tolerance: d_neg_u(),
            step_retries: 0,
            dt_check_fraction: 0.0,
        }
    }
}

/// How a material's density evolves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DensityName {
    /// Kernel summation (gases).
    #[default]
    Summation,
    /// Continuity equation (liquids, solids).
    Continuity,
}

/// `[[materials]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Name regions refer to.
    pub name: String,
    /// Equation of state (`type` plus parameters, see docs/eos.md).
    pub eos: EosSpec,
    /// Density update (default `summation`).
    #[serde(default)]
    pub density: DensityName,
    /// Strength model (docs/strength.md): absent or `{ type = "none" }` for a fluid,
    /// `elastic-plastic` or `library` for a solid, whose particles then carry deviatoric
    /// stress (FSISPH only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strength: Option<StrengthSpec>,
}

/// A region's shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// Axis-aligned box `[lo, hi)`.
    Box {
        /// Lower corner.
        lo: Vec<f64>,
        /// Upper corner.
        hi: Vec<f64>,
    },
    /// Ball `|x − center| < radius`.
    Ball {
        /// Centre.
        center: Vec<f64>,
        /// Radius.
        radius: f64,
    },
}

impl ShapeSpec {
    /// Bounding box `(lo, hi)` of the shape.
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        match self {
            ShapeSpec::Box { lo, hi } => (lo.clone(), hi.clone()),
            ShapeSpec::Ball { center, radius } => (
                center.iter().map(|c| c - radius).collect(),
                center.iter().map(|c| c + radius).collect(),
            ),
        }
    }
}

/// Lattice a region fills its shape with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LatticeKind {
    /// Cell-centred cubic lattice.
    #[default]
    Cubic,
    /// 2-D hexagonal packing.
    Hexagonal,
}

/// `[[regions]]`: particles of one material on a lattice inside a shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// Material name.
    pub material: String,
    /// Shape.
    pub shape: ShapeSpec,
    /// Lattice (default `cubic`).
    #[serde(default)]
    pub lattice: LatticeKind,
    /// Lattice spacing (one of `spacing`, `n`, `mass_match`).
    #[serde(default)]
    pub spacing: Option<f64>,
    /// Lattice points per axis over the shape's bounding box.
    #[serde(default)]
    pub n: Option<Vec<usize>>,
    /// Spacing that gives the particle mass of region 0 (equal-mass particles).
    #[serde(default)]
    pub mass_match: bool,
    /// Density (> 0).
    pub rho: f64,
    /// Pressure (≥ 0); u follows from the EOS. Exactly one of `pressure`, `u`.
    #[serde(default)]
    pub pressure: Option<f64>,
    /// Specific internal energy (≥ 0).
    #[serde(default)]
    pub u: Option<f64>,
    /// Velocity (length `dim`; default zero).
    #[serde(default)]
    pub velocity: Option<Vec<f64>>,
}

/// Side of a wall the fluid is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SideName {
    /// Fluid above the wall coordinate.
    Lower,
    /// Fluid below the wall coordinate.
    Upper,
}

/// `[[boundaries]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum BoundarySpec {
    /// A free-slip plane wall by mirror ghosts.
    ReflectingWall {
        /// Normal axis (0 = x), < dim.
        axis: usize,
        /// Wall coordinate.
        position: f64,
        /// Side of the fluid.
        side: SideName,
    },
    /// An inflow plane: a buffer of prescribed-state layers outside the plane, fed with new
    /// layers as the flow carries them in.
    Inflow {
        /// Normal axis, < dim.
        axis: usize,
        /// Plane coordinate.
        position: f64,
        /// Side of the interior (`lower`: the interior is above the plane, flow along +axis).
        side: SideName,
        /// Material of the inflowing particles (a `materials.name`).
        material: String,
        /// Density.
        rho: f64,
        /// Pressure (u from the EOS); exactly one of `pressure` and `u`.
        #[serde(default)]
        pressure: Option<f64>,
        /// Specific internal energy.
        #[serde(default)]
        u: Option<f64>,
        /// Speed into the domain (> 0).
        speed: f64,
        /// Lattice spacing of the layers (along the axis and across it).
        spacing: f64,
    },
    /// An outflow plane: particles more than a support radius beyond it are removed.
    Outflow {
        /// Normal axis, < dim.
        axis: usize,
        /// Plane coordinate.
        position: f64,
        /// Side of the interior (`upper`: the interior is below the plane).
        side: SideName,
    },
}

impl BoundarySpec {
    /// The plane's normal axis and coordinate.
    pub fn plane(&self) -> (usize, f64) {
        match self {
            BoundarySpec::ReflectingWall { axis, position, .. }
            | BoundarySpec::Inflow { axis, position, .. }
            | BoundarySpec::Outflow { axis, position, .. } => (*axis, *position),
        }
    }
}

/// `[gravity]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravitySpec {
    /// Acceleration (length `dim`).
    pub g: Vec<f64>,
}

/// How an energy source splits its energy over its particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Weighting {
    /// Kernel-weighted: w_i = W(r_i, h_s) with the support just beyond the k-th particle.
    #[default]
    Kernel,
    /// Equal shares E/k.
    Equal,
}

/// `[[sources]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SourceSpec {
    /// Deposit `energy` into the `particles` nearest particles to `center` at t = 0.
    EnergyPoint {
        /// Energy (> 0).
        energy: f64,
        /// Centre (length `dim`).
        center: Vec<f64>,
        /// Number of particles k ≥ 1.
        particles: usize,
        /// Split (default `kernel`).
        #[serde(default)]
        weighting: Weighting,
    },
}

/// Snapshot formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Format {
    /// VTK XML `.vtu` with a `.pvd` series.
    Vtu,
    /// CSV with the `final.csv` columns.
    Csv,
}

/// Fields a render or plot can show.
pub const RENDER_FIELDS: [&str; 7] = ["rho", "p", "u", "v", "cs", "h", "mass"];

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Simulated time between snapshots (default: only the first and the last).
    #[serde(default)]
    pub snapshot_every: Option<f64>,
    /// Snapshot formats (default `["vtu"]`).
    #[serde(default = "d_formats")]
    pub formats: Vec<Format>,
    /// Field of the final PNG, one of [`RENDER_FIELDS`] (default `rho`).
    #[serde(default = "d_field")]
    pub render_field: String,
    /// Write `final.png` (default true).
    #[serde(default = "d_true")]
    pub png: bool,
    /// Checkpoint every this many steps (default: none besides stop and error).
    #[serde(default)]
    pub checkpoint_every: Option<u64>,
    /// Checkpoint every this many wall-clock seconds.
    #[serde(default)]
    pub checkpoint_wall_seconds: Option<f64>,
    /// Simulated time between samples of the problem's diagnostics (`diagnostics.csv`;
    /// scenes with a `[setup]` only; default end_time / 60).
    #[serde(default)]
    pub diagnostics_every: Option<f64>,
    /// Reference values of diagnostics (e.g. `{ mode_amplitude = 0.148 }`), drawn as
    /// horizontal lines on the comparison app's time-series plots.
    #[serde(default)]
    pub references: std::collections::BTreeMap<String, f64>,
}

fn d_formats() -> Vec<Format> {
    vec![Format::Vtu]
}
fn d_field() -> String {
    "rho".into()
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            snapshot_every: None,
            formats: d_formats(),
            render_field: d_field(),
            png: true,
            checkpoint_every: None,
            checkpoint_wall_seconds: None,
            diagnostics_every: None,
            references: std::collections::BTreeMap::new(),
        }
    }
}

/// `[setup]`: a built-in 2-D problem (paper §IV; validation.md §4–§7). `materials` maps the
/// problem's material roles, in the order given per variant, to `[[materials]]` names; the
/// same name twice runs the problem with one material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum SetupSpec {
    /// McNally et al. (2012) smooth Kelvin–Helmholtz, unit periodic box; roles `[outer, inner]`.
    KhMcnally(KhSetup),
    /// The paper's sharp Kelvin–Helmholtz band; roles `[outer, inner]`.
    KhSharp(KhSetup),
    /// The paper's Rayleigh–Taylor layers; roles `[heavy, light]`.
    RayleighTaylor(RtSetup),
    /// The blob test; roles `[wind, blob]`.
    Blob(BlobSetup),
    /// The shock–water column; roles `[air, water]`.
    ShockWaterColumn(WaterColumnSetup),
}

impl SetupSpec {
    /// The scene name of the variant.
    pub fn name(&self) -> &'static str {
        match self {
            SetupSpec::KhMcnally(_) => "kh-mcnally",
            SetupSpec::KhSharp(_) => "kh-sharp",
            SetupSpec::RayleighTaylor(_) => "rayleigh-taylor",
            SetupSpec::Blob(_) => "blob",
            SetupSpec::ShockWaterColumn(_) => "shock-water-column",
        }
    }

    /// The material names, in role order.
    pub fn materials(&self) -> &[String] {
        match self {
            SetupSpec::KhMcnally(k) | SetupSpec::KhSharp(k) => &k.materials,
            SetupSpec::RayleighTaylor(r) => &r.materials,
            SetupSpec::Blob(b) => &b.materials,
            SetupSpec::ShockWaterColumn(w) => &w.materials,
        }
    }
}

/// Kelvin–Helmholtz parameters (both variants).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KhSetup {
    /// Lattice points per axis (≥ 4).
    pub n: usize,
    /// v_y amplitude of the sin(4πx) seed (≥ 0; default 0.01; 0 = the at-rest shear variant).
    #[serde(default = "d_kh_amp")]
    pub amplitude: f64,
    /// Outer density (default 1).
    #[serde(default = "d_one")]
    pub rho_outer: f64,
    /// Inner density (default 2).
    #[serde(default = "d_two")]
    pub rho_inner: f64,
    /// Shear speed: outer/inner move at ±speed (default 0.5; 0 with amplitude 0 is at rest).
    #[serde(default = "d_half")]
    pub speed: f64,
    /// Uniform pressure (default 2.5).
    #[serde(default = "d_p_kh")]
    pub pressure: f64,
    /// Material names `[outer, inner]`.
    pub materials: Vec<String>,
}

/// Rayleigh–Taylor parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RtSetup {
    /// Lattice points along x (≥ 4).
    pub nx: usize,
    /// Lattice points along y (≥ 4).
    pub ny: usize,
    /// Interface displacement amplitude (default 0.01; 0 = the hydrostatic variant).
    #[serde(default = "d_kh_amp")]
    pub amplitude: f64,
    /// Heavy density at the interface (default 1).
    #[serde(default = "d_one")]
    pub rho_heavy: f64,
    /// Light density at the interface (default 0.5).
    #[serde(default = "d_half")]
    pub rho_light: f64,
    /// Interface pressure (default 2.5).
    #[serde(default = "d_p_kh")]
    pub pressure: f64,
    /// Gravity magnitude, pointing −y (default 0.5).
    #[serde(default = "d_half")]
    pub g: f64,
    /// Material names `[heavy, light]`.
    pub materials: Vec<String>,
}

/// Blob-test parameters (box [0,40]×[0,10], blob radius 1 at (5,5), ρ_wind = 1, P = 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlobSetup {
    /// Wind lattice points along x (≥ 4).
    pub nx: usize,
    /// Wind lattice points along y (≥ 4).
    pub ny: usize,
    /// Wind Mach number with respect to the wind's sound speed (≥ 0; default 1.6; 0 = at rest).
    #[serde(default = "d_blob_mach")]
    pub mach: f64,
    /// Density contrast χ (default 10).
    #[serde(default = "d_ten")]
    pub chi: f64,
    /// Material names `[wind, blob]`.
    pub materials: Vec<String>,
}

/// Shock–water-column parameters (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterColumnSetup {
    /// Conformal rings per column radius (≥ 2).
    pub n_radius: usize,
    /// Column radius (default 0.011 m).
    #[serde(default = "d_radius")]
    pub radius: f64,
    /// Pre-shock air density (default 1.17 kg/m³, the reference script's).
    #[serde(default = "d_rho_air")]
    pub rho_air: f64,
    /// Pre-shock pressure of air and water (default 1.01e5 Pa).
    #[serde(default = "d_p_air")]
    pub pressure: f64,
    /// Water density (default 1000 kg/m³).
    #[serde(default = "d_rho_water")]
    pub rho_water: f64,
    /// Shock Mach number (≥ 1; default 2.4; 1 = no shock, the at-rest variant).
    #[serde(default = "d_shock_mach")]
    pub mach: f64,
    /// Material names `[air, water]`.
    pub materials: Vec<String>,
}

fn d_kh_amp() -> f64 {
    0.01
}
fn d_half() -> f64 {
    0.5
}
fn d_p_kh() -> f64 {
    2.5
}
fn d_ten() -> f64 {
    10.0
}
fn d_blob_mach() -> f64 {
    1.6
}
fn d_radius() -> f64 {
    0.011
}
fn d_rho_air() -> f64 {
    1.17
}
fn d_p_air() -> f64 {
    1.01e5
}
fn d_rho_water() -> f64 {
    1000.0
}
fn d_shock_mach() -> f64 {
    2.4
}

/// One side of a Riemann problem.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GasStateSpec {
    /// Density (> 0).
    pub rho: f64,
    /// Velocity.
    #[serde(default)]
    pub v: f64,
    /// Pressure (≥ 0; may be negative down to −p_inf for a stiffened gas).
    pub p: f64,
    /// This side's γ (default: `exact.gamma`).
    #[serde(default)]
    pub gamma: Option<f64>,
    /// This side's stiffened-gas P∞ (default 0: a gamma-law gas), as in
    /// P = (γ−1)ρu − γP∞.
    #[serde(default)]
    pub p_inf: Option<f64>,
}

/// How L1 errors against the exact solution are formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NormKind {
    /// Mean |error| over the particles in the window.
    #[default]
    Mean,
    /// Σ Δx |error| over the window (1-D; Spheral's gridpnorm).
    Integral,
}

/// `[exact]`: the exact solution the runner compares with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ExactSpec {
    /// 1-D Riemann problem of two gamma-law gases, or of two stiffened gases when a side
    /// gives `gamma`/`p_inf` (the water–air tube).
    Riemann {
        /// Ratio of specific heats (> 1).
        gamma: f64,
        /// Diaphragm position.
        x0: f64,
        /// Left state.
        left: GasStateSpec,
        /// Right state.
        right: GasStateSpec,
        /// Window `[a, b]` of the error norms (default: the whole domain).
        #[serde(default)]
        window: Option<[f64; 2]>,
        /// Norm (default `mean`).
        #[serde(default)]
        norm: NormKind,
    },
    /// Noh implosion towards `center` (1-D: towards the wall at `center`).
    Noh {
        /// Ratio of specific heats (> 1).
        gamma: f64,
        /// Initial density (> 0).
        rho0: f64,
        /// Infall speed (> 0).
        v0: f64,
        /// Centre of the implosion (length `dim`; default the origin).
        #[serde(default)]
        center: Option<Vec<f64>>,
        /// Window in radius.
        #[serde(default)]
        window: Option<[f64; 2]>,
        /// Norm (default `mean`).
        #[serde(default)]
        norm: NormKind,
    },
    /// Sedov–Taylor point blast.
    Sedov {
        /// Blast energy (> 0).
        energy: f64,
        /// Ambient density (> 0).
        rho0: f64,
        /// Ratio of specific heats in (1, 2).
        gamma: f64,
        /// Centre (length `dim`).
        center: Vec<f64>,
        /// Window in radius.
        #[serde(default)]
        window: Option<[f64; 2]>,
    },
}

impl Scene {
    /// Read, override, parse and validate a scene file.
    pub fn load(path: impl AsRef<Path>, overrides: Vec<String>) -> Result<Self, SceneError> {
        SceneSource::read(path, overrides)?.parse()
    }

    /// Every physics problem of the scene at once (empty `Ok` when it is consistent).
    pub fn validate(&self) -> Result<(), Vec<Issue>> {
        let issues = validate::validate(self);
        if issues.is_empty() {
            Ok(())
        } else {
            Err(issues)
        }
    }
}

#[cfg(test)]
mod tests;

//! `summary.json`: the machine-readable digest of a run that scripts and the comparison app
//! read.

use crate::{IoError, atomic_write};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Digest of a finished (or interrupted) run, written as `summary.json`.
///
/// Key names are part of the project's output contract; `extra` holds any further
/// diagnostics (e.g. `"l1_rho"`, `"cloud_mass_fraction"`), sorted by name. All floats must be
/// finite: JSON has no NaN, and serde_json would silently write `null`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSummary {
    /// Number of time steps taken.
    pub steps: u64,
    /// Simulation time at the end of the run.
    pub end_time: f64,
    /// Wall-clock time of the stepping loop, seconds.
    pub wall_seconds: f64,
    /// Number of particles.
    pub particles: u64,
    /// Throughput: `particles · steps / wall_seconds`.
    pub particle_steps_per_second: f64,
    /// `(E_end − E_0)/|E_0|` for the total energy E (kinetic + internal + potential).
    pub energy_error_relative: f64,
    /// `|P_end − P_0|` of the total linear momentum (norm), in the scene's units.
    pub momentum_error: f64,
    /// Hydro formulation: `"sph"`, `"psph"` or `"fsisph"`.
    pub formulation: String,
    /// Scene name (or file).
    pub scene: String,
    /// Number of worker threads.
    pub threads: u64,
    /// Spatial dimension (1, 2 or 3).
    pub dimension: u8,
    /// Further named diagnostics.
    #[serde(default)]
    pub extra: BTreeMap<String, f64>,
}

impl RunSummary {
    /// Check that every float is finite, naming the first that is not.
    pub fn validate(&self) -> Result<(), IoError> {
        let named = [
            ("end_time", self.end_time),
            ("wall_seconds", self.wall_seconds),
            ("particle_steps_per_second", self.particle_steps_per_second),
            ("energy_error_relative", self.energy_error_relative),
            ("momentum_error", self.momentum_error),
        ];
        let extra = self.extra.iter().map(|(k, v)| (k.as_str(), *v));
        for (name, v) in named.into_iter().chain(extra) {
            if !v.is_finite() {
                return Err(IoError::invalid(
                    format!("RunSummary.{name}"),
                    format!("{v}; must be finite (JSON has no NaN or infinity)"),
                ));
            }
        }
        if !(1..=3).contains(&self.dimension) {
            return Err(IoError::invalid(
                "RunSummary.dimension",
                format!("{}; allowed: 1, 2 or 3", self.dimension),
            ));
        }
        Ok(())
    }
}

/// Write `summary` as pretty-printed JSON (atomically), after [`RunSummary::validate`].
///
/// ```
/// use sph_io::{RunSummary, read_summary, write_summary};
/// let dir = std::env::temp_dir().join(format!("sph-io-doc-summary-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let s = RunSummary {
///     steps: 100, end_time: 0.2, wall_seconds: 1.5, particles: 400,
///     particle_steps_per_second: 400.0 * 100.0 / 1.5, energy_error_relative: -1e-12,
///     momentum_error: 0.0, formulation: "sph".into(), scene: "sod".into(), threads: 2,
///     dimension: 1, extra: Default::default(),
/// };
/// write_summary(dir.join("summary.json"), &s).unwrap();
/// assert_eq!(read_summary(dir.join("summary.json")).unwrap(), s);
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn write_summary(path: impl AsRef<Path>, summary: &RunSummary) -> Result<(), IoError> {
    summary.validate()?;
    let path = path.as_ref();
    let text = serde_json::to_string_pretty(summary).map_err(|source| IoError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    atomic_write(path, |w| {
        std::io::Write::write_all(w, text.as_bytes())?;
        std::io::Write::write_all(w, b"\n")
    })
}

/// Read a `summary.json` written by [`write_summary`].
pub fn read_summary(path: impl AsRef<Path>) -> Result<RunSummary, IoError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| IoError::io(path, e))?;
    serde_json::from_str(&text).map_err(|source| IoError::Json {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::TestDir;

    fn sample() -> RunSummary {
        let mut extra = BTreeMap::new();
        extra.insert("l1_rho".to_string(), 0.1 + 0.2);
        RunSummary {
            steps: 1234,
            end_time: 0.2,
            wall_seconds: 3.25,
            particles: 10_000,
            particle_steps_per_second: 1234.0 * 10_000.0 / 3.25,
            energy_error_relative: -2.5e-13,
            momentum_error: 1e-17,
            formulation: "fsisph".into(),
            scene: "shocktube".into(),
            threads: 2,
            dimension: 2,
            extra,
        }
    }

    #[test]
    fn summary_keys_and_round_trip() {
        let d = TestDir::new("summary");
        let p = d.path().join("summary.json");
        let s = sample();
        write_summary(&p, &s).unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let obj = v.as_object().unwrap();
        for key in [
            "steps",
            "end_time",
            "wall_seconds",
            "particles",
            "particle_steps_per_second",
            "energy_error_relative",
            "momentum_error",
            "formulation",
            "scene",
            "threads",
            "extra",
        ] {
            assert!(obj.contains_key(key), "missing {key}");
        }
        assert_eq!(obj["steps"], 1234);
        assert_eq!(
            obj["extra"]["l1_rho"].as_f64().unwrap().to_bits(),
            (0.1f64 + 0.2).to_bits()
        );
        // serde_json writes f64 with shortest round-trip digits: exact bits back.
        let back = read_summary(&p).unwrap();
        assert_eq!(back, s);
        assert_eq!(
            back.energy_error_relative.to_bits(),
            s.energy_error_relative.to_bits()
        );
    }

    #[test]
    fn non_finite_values_are_refused_by_name() {
        let d = TestDir::new("summarynan");
        let p = d.path().join("summary.json");
        let mut s = sample();
        s.energy_error_relative = f64::NAN;
        let e = write_summary(&p, &s).unwrap_err();
        assert!(
            e.to_string().contains("RunSummary.energy_error_relative"),
            "{e}"
        );
        let mut s = sample();
        s.extra.insert("bad".into(), f64::INFINITY);
        let e = write_summary(&p, &s).unwrap_err();
        assert!(e.to_string().contains("RunSummary.bad"), "{e}");
        assert!(!p.exists());
    }
}

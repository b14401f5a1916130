//! `report.json` (schema [`REPORT_SCHEMA`]) and `report.md`.

use crate::diagnostics::{Diagnostics, sample_indices};
use crate::{CompareError, formulation_label};
use serde::{Deserialize, Serialize};
use sph_io::{RunSummary, atomic_write};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Identifies the layout of `report.json`; bumped whenever a field changes meaning or is
/// removed (adding a field keeps the version).
pub const REPORT_SCHEMA: &str = "fsisph-compare/1";

/// How many sample times of each diagnostic the report lists.
pub const DIAGNOSTIC_SAMPLES: usize = 8;

/// The definition of the cost figure, written into both reports.
pub const COST_DEFINITION: &str = "core_us_per_particle_step = wall_seconds × threads × 1e6 / (particles × steps): \
     core-microseconds spent per particle per time step (lower is cheaper; comparable \
     between runs with different thread counts only as far as the threads scale perfectly)";

/// Core-microseconds per particle-step, `wall_seconds · threads · 1e6 / (particles · steps)`;
/// `None` for a run without particles or steps (nothing to divide by).
///
/// ```
/// // 2 s on 2 threads for 1000 particles × 400 steps: 4e6 core-µs / 4e5 particle-steps.
/// assert_eq!(compare::core_us_per_particle_step(2.0, 2, 1000, 400), Some(10.0));
/// assert_eq!(compare::core_us_per_particle_step(1.0, 1, 1000, 0), None);
/// ```
pub fn core_us_per_particle_step(
    wall_seconds: f64,
    threads: u64,
    particles: u64,
    steps: u64,
) -> Option<f64> {
    let particle_steps = particles as f64 * steps as f64;
    (particle_steps > 0.0).then(|| wall_seconds * threads as f64 * 1e6 / particle_steps)
}

/// One sample of a diagnostic.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time.
    pub t: f64,
    /// Value.
    pub value: f64,
}

/// One diagnostic of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticEntry {
    /// The last sample.
    #[serde(rename = "final")]
    pub last: Sample,
    /// Up to [`DIAGNOSTIC_SAMPLES`] samples spread evenly in time ([`sample_indices`]),
    /// first and last included.
    pub samples: Vec<Sample>,
}

/// One formulation's run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunEntry {
    /// `"sph"`, `"psph"` or `"fsisph"`.
    pub formulation: String,
    /// Panel label (`"SPH"`, `"PSPH"`, `"FSISPH"`).
    pub label: String,
    /// Run directory relative to the comparison directory (the formulation's name).
    pub dir: String,
    /// Number of particles.
    pub particles: u64,
    /// Time steps taken.
    pub steps: u64,
    /// Simulated time reached.
    pub end_time: f64,
    /// Wall-clock seconds of the stepping loop.
    pub wall_seconds: f64,
    /// Worker threads of the run.
    pub threads: u64,
    /// `particles · steps / wall_seconds`.
    pub particle_steps_per_second: f64,
    /// See [`COST_DEFINITION`]; `null` for a run without steps.
    pub core_us_per_particle_step: Option<f64>,
    /// `(E_end − E_0)/|E_0|`.
    pub energy_error_relative: f64,
    /// Relative momentum error (see docs/cli.md).
    pub momentum_error: f64,
    /// L1 errors against the exact solution (`l1_rho`, `l1_v`, `l1_p`, `l1_u`); empty when
    /// the scene has none.
    pub l1: BTreeMap<String, f64>,
    /// The run's `diagnostics.csv` columns with at least one sample, by name.
    pub diagnostics: BTreeMap<String, DiagnosticEntry>,
}

impl RunEntry {
    /// The entry of a run from its `summary.json` and (optional) `diagnostics.csv`.
    pub fn new(summary: &RunSummary, diagnostics: Option<&Diagnostics>) -> Self {
        let l1 = summary
            .extra
            .iter()
            .filter(|(k, _)| k.starts_with("l1_"))
            .map(|(k, v)| (k.clone(), *v))
            .collect();
        let diag = diagnostic_entries(diagnostics);
        Self {
            formulation: summary.formulation.clone(),
            label: formulation_label(&summary.formulation),
            dir: summary.formulation.clone(),
            particles: summary.particles,
            steps: summary.steps,
            end_time: summary.end_time,
            wall_seconds: summary.wall_seconds,
            threads: summary.threads,
            particle_steps_per_second: summary.particle_steps_per_second,
            core_us_per_particle_step: core_us_per_particle_step(
                summary.wall_seconds,
                summary.threads,
                summary.particles,
                summary.steps,
            ),
            energy_error_relative: summary.energy_error_relative,
            momentum_error: summary.momentum_error,
            l1,
            diagnostics: diag,
        }
    }
}

/// The entries of a run's `diagnostics.csv` columns that have at least one sample.
fn diagnostic_entries(diagnostics: Option<&Diagnostics>) -> BTreeMap<String, DiagnosticEntry> {
    let mut diag = BTreeMap::new();
    let Some(d) = diagnostics else {
        return diag;
    };
    let picks = sample_indices(&d.time, DIAGNOSTIC_SAMPLES);
    for (name, col) in d.names.iter().zip(&d.columns) {
        let Some(&last) = col.last() else { continue };
        let sample = |i: usize| Sample {
            t: d.time[i],
            value: col[i],
        };
        diag.insert(
            name.clone(),
            DiagnosticEntry {
                last: Sample {
                    t: d.time[col.len() - 1],
                    value: last,
                },
                samples: picks.iter().map(|&i| sample(i)).collect(),
            },
        );
    }
    diag
}

/// A formulation whose run did not finish: left out of the runs' table and the field image,
/// but its error and the diagnostics it wrote before it stopped are kept (a formulation that
/// breaks down part-way is a result of the comparison, not a gap in it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailedRun {
    /// `"sph"`, `"psph"` or `"fsisph"`.
    pub formulation: String,
    /// Panel label.
    pub label: String,
    /// The error (for a run that stopped: its `error.txt`).
    pub error: String,
    /// The `diagnostics.csv` columns it wrote before it stopped (empty if none).
    pub diagnostics: BTreeMap<String, DiagnosticEntry>,
}

impl FailedRun {
    /// The entry of a failed run from its error and (optional) `diagnostics.csv`.
    pub fn new(formulation: &str, error: &str, diagnostics: Option<&Diagnostics>) -> Self {
        Self {
            formulation: formulation.into(),
            label: formulation_label(formulation),
            error: error.trim().into(),
            diagnostics: diagnostic_entries(diagnostics),
        }
    }

    /// The label of its curves and table rows: `"PSPH (stopped)"`.
    pub fn curve_label(&self) -> String {
        format!("{} (stopped)", self.label)
    }
}

/// The comparison, as written to `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// [`REPORT_SCHEMA`].
    pub schema: String,
    /// Scene name (`scene.name`).
    pub scene: String,
    /// The scene file.
    pub scene_file: String,
    /// `--set` overrides given (the formulation override of each run is not listed).
    pub overrides: Vec<String>,
    /// Spatial dimension.
    pub dimension: usize,
    /// The field of the image (`rho`, `p`, `u`, `v`, `cs`, `h`, `mass`).
    pub field: String,
    /// `"sequential"` or `"concurrent"`.
    pub schedule: String,
    /// [`COST_DEFINITION`].
    pub cost_definition: String,
    /// One entry per formulation, in the order requested.
    pub runs: Vec<RunEntry>,
    /// The field image (`<field>.png`), relative to the comparison directory.
    pub field_image: Option<String>,
    /// Diagnostic name → its time-series plot, relative to the comparison directory.
    pub diagnostic_images: BTreeMap<String, String>,
    /// Remarks (e.g. that no run wrote `diagnostics.csv`).
    pub notes: Vec<String>,
    /// Formulations whose run failed, in the order requested (absent in reports written
    /// before this field existed).
    #[serde(default)]
    pub failed: Vec<FailedRun>,
}

impl Report {
    /// Check that every float is finite (JSON has no NaN: serde_json would write `null`),
    /// naming the first that is not.
    pub fn validate(&self) -> Result<(), CompareError> {
        for r in &self.runs {
            let mut named: Vec<(String, f64)> = vec![
                ("end_time".into(), r.end_time),
                ("wall_seconds".into(), r.wall_seconds),
                (
                    "particle_steps_per_second".into(),
                    r.particle_steps_per_second,
                ),
                ("energy_error_relative".into(), r.energy_error_relative),
                ("momentum_error".into(), r.momentum_error),
            ];
            if let Some(c) = r.core_us_per_particle_step {
                named.push(("core_us_per_particle_step".into(), c));
            }
            named.extend(r.l1.iter().map(|(k, v)| (format!("l1.{k}"), *v)));
            if let Some((name, v)) = named.iter().find(|(_, v)| !v.is_finite()) {
                return Err(CompareError::NotFinite {
                    what: format!("{}: {name}", r.formulation),
                    value: *v,
                });
            }
        }
        Ok(())
    }

    /// Write `report.json` (pretty-printed, atomically) after [`Report::validate`].
    pub fn write_json(&self, path: &Path) -> Result<(), CompareError> {
        self.validate()?;
        let text = serde_json::to_string_pretty(self).map_err(|e| CompareError::File {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        atomic_write(path, |w| {
            std::io::Write::write_all(w, text.as_bytes())?;
            std::io::Write::write_all(w, b"\n")
        })?;
        Ok(())
    }

    /// The markdown report: a table of the runs, the diagnostics and the image links.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# Comparison: {}\n", self.scene);
        let overrides = if self.overrides.is_empty() {
            String::new()
        } else {
            format!(
                " with {}",
                self.overrides
                    .iter()
                    .map(|o| format!("`--set {o}`"))
                    .collect::<Vec<_>>()
                    .join(" ")
            )
        };
        let _ = writeln!(
            s,
            "Scene `{}`{overrides}, {}-D, runs {}; only `scene.formulation` differs between \
             the runs.\n",
            self.scene_file, self.dimension, self.schedule
        );
        let l1_keys: Vec<&String> = {
            let mut k: Vec<&String> = self.runs.iter().flat_map(|r| r.l1.keys()).collect();
            k.sort();
            k.dedup();
            k
        };
        let mut head = String::from(
            "| formulation | particles | steps | t_end | wall s | threads | core-µs / particle-step | ΔE/E | momentum error |",
        );
        let mut rule = String::from("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
        for k in &l1_keys {
            let _ = write!(head, " {} |", k.replace('_', " "));
            rule.push_str("---:|");
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for r in &self.runs {
            let cost = r
                .core_us_per_particle_step
                .map_or("n/a".to_string(), |c| format!("{c:.3}"));
            let _ = write!(
                s,
                "| {} | {} | {} | {} | {:.2} | {} | {cost} | {:.3e} | {:.3e} |",
                r.label,
                r.particles,
                r.steps,
                r.end_time,
                r.wall_seconds,
                r.threads,
                r.energy_error_relative,
                r.momentum_error
            );
            for k in &l1_keys {
                match r.l1.get(*k) {
                    Some(v) => {
                        let _ = write!(s, " {v:.5} |");
                    }
                    None => s.push_str(" – |"),
                }
            }
            s.push('\n');
        }
        let _ = writeln!(s, "\n{}\n", COST_DEFINITION);
        if !self.failed.is_empty() {
            s.push_str("## Runs that did not finish\n\nLeft out of the table and the image");
            s.push_str(if self.failed.iter().any(|f| !f.diagnostics.is_empty()) {
                "; the diagnostics they wrote before they stopped are in the tables below.\n\n"
            } else {
                ".\n\n"
            });
            for f in &self.failed {
                let _ = writeln!(s, "- **{}**: {}", f.label, f.error.replace('\n', " "));
            }
            s.push('\n');
        }
        if let Some(img) = &self.field_image {
            let _ = writeln!(
                s,
                "## {} at the final time\n\n![{}]({img})\n",
                self.field, self.field
            );
        }
        let mut names: Vec<&String> = self
            .runs
            .iter()
            .flat_map(|r| r.diagnostics.keys())
            .chain(self.failed.iter().flat_map(|f| f.diagnostics.keys()))
            .collect();
        names.sort();
        names.dedup();
        if !names.is_empty() {
            s.push_str("## Diagnostics\n\n");
        }
        for name in names {
            let _ = writeln!(s, "### {name}\n");
            s.push_str("| formulation | final (t) | samples (t: value) |\n|---|---|---|\n");
            let rows = self
                .runs
                .iter()
                .map(|r| (r.label.clone(), &r.diagnostics))
                .chain(
                    self.failed
                        .iter()
                        .map(|f| (f.curve_label(), &f.diagnostics)),
                );
            for (label, diagnostics) in rows {
                if let Some(d) = diagnostics.get(name) {
                    let samples: Vec<String> = d
                        .samples
                        .iter()
                        .map(|p| format!("{}: {:.4e}", p.t, p.value))
                        .collect();
                    let _ = writeln!(
                        s,
                        "| {label} | {:.6e} ({}) | {} |",
                        d.last.value,
                        d.last.t,
                        samples.join(", ")
                    );
                }
            }
            s.push('\n');
            if let Some(img) = self.diagnostic_images.get(name) {
                let _ = writeln!(s, "![{name}]({img})\n");
            }
        }
        for n in &self.notes {
            let _ = writeln!(s, "Note: {n}\n");
        }
        s
    }

    /// Write `report.md` atomically.
    pub fn write_markdown(&self, path: &Path) -> Result<(), CompareError> {
        let text = self.markdown();
        atomic_write(path, |w| std::io::Write::write_all(w, text.as_bytes()))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(formulation: &str) -> RunSummary {
        let mut extra = BTreeMap::new();
        extra.insert("l1_rho".to_string(), 0.004);
        extra.insert("energy_final".to_string(), 2.5);
        RunSummary {
            steps: 200,
            end_time: 0.2,
            wall_seconds: 1.5,
            particles: 450,
            particle_steps_per_second: 450.0 * 200.0 / 1.5,
            energy_error_relative: 1e-15,
            momentum_error: 0.18,
            formulation: formulation.into(),
            scene: "sod".into(),
            threads: 2,
            dimension: 1,
            extra,
        }
    }

    #[test]
    fn cost_is_core_microseconds_per_particle_step() {
        // 1.5 s × 2 threads = 3e6 core-µs over 450 × 200 = 9e4 particle-steps.
        let c = core_us_per_particle_step(1.5, 2, 450, 200).unwrap();
        assert!((c - 3e6 / 9e4).abs() < 1e-12, "{c}");
        assert_eq!(core_us_per_particle_step(1.5, 2, 0, 200), None);
        // Consistent with the summary's throughput: cost = threads · 1e6 / throughput.
        let e = RunEntry::new(&summary("psph"), None);
        let from_rate = 2.0 * 1e6 / e.particle_steps_per_second;
        assert!((e.core_us_per_particle_step.unwrap() - from_rate).abs() < 1e-9);
    }

    #[test]
    fn entry_takes_l1_only_and_samples_diagnostics() {
        let text: String = std::iter::once("t,mix,empty_never\n".to_string())
            .chain((0..=20).map(|k| format!("{},{},0\n", k as f64 * 0.01, k * k)))
            .collect();
        let d = Diagnostics::parse(&text).unwrap();
        let e = RunEntry::new(&summary("fsisph"), Some(&d));
        assert_eq!(e.label, "FSISPH");
        assert_eq!(e.l1.keys().collect::<Vec<_>>(), ["l1_rho"]);
        let mix = &e.diagnostics["mix"];
        assert_eq!(
            mix.last,
            Sample {
                t: 0.2,
                value: 400.0
            }
        );
        assert_eq!(mix.samples.len(), DIAGNOSTIC_SAMPLES);
        assert_eq!(mix.samples[0], Sample { t: 0.0, value: 0.0 });
        assert_eq!(mix.samples[7], mix.last);
        // A column without samples is left out, not reported as 0.
        let hdr = Diagnostics::parse("t,a\n").unwrap();
        assert!(
            RunEntry::new(&summary("sph"), Some(&hdr))
                .diagnostics
                .is_empty()
        );
    }

    fn report() -> Report {
        let d = Diagnostics::parse("t,mix\n0,0\n0.1,0.5\n").unwrap();
        Report {
            schema: REPORT_SCHEMA.into(),
            scene: "sod".into(),
            scene_file: "scenes/sod.toml".into(),
            overrides: vec!["regions.0.n=[100]".into()],
            dimension: 1,
            field: "rho".into(),
            schedule: "sequential".into(),
            cost_definition: COST_DEFINITION.into(),
            runs: vec![
                RunEntry::new(&summary("sph"), Some(&d)),
                RunEntry::new(&summary("fsisph"), None),
            ],
            field_image: Some("rho.png".into()),
            diagnostic_images: [("mix".to_string(), "mix.png".to_string())].into(),
            notes: vec![],
            failed: vec![],
        }
    }

    #[test]
    fn json_round_trips_and_refuses_nan() {
        let dir = std::env::temp_dir().join(format!("compare-report-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let r = report();
        let p = dir.join("report.json");
        r.write_json(&p).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let back: Report = serde_json::from_str(&text).unwrap();
        assert_eq!(back, r);
        // The documented key names.
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["schema"], REPORT_SCHEMA);
        assert!(v["runs"][0]["diagnostics"]["mix"]["final"]["value"].is_number());
        assert!(v["runs"][0]["core_us_per_particle_step"].is_number());
        let mut bad = r.clone();
        bad.runs[1].momentum_error = f64::NAN;
        let e = bad
            .write_json(&dir.join("bad.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("fsisph: momentum_error"), "{e}");
        assert!(!dir.join("bad.json").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn markdown_has_table_rows_images_and_diagnostics() {
        let md = report().markdown();
        assert!(
            md.contains("| SPH | 450 | 200 | 0.2 | 1.50 | 2 | 33.333 |"),
            "{md}"
        );
        assert!(md.contains("| FSISPH | 450 |"));
        assert!(md.contains("l1 rho |") && md.contains(" 0.00400 |"));
        assert!(md.contains("![rho](rho.png)"));
        assert!(md.contains("### mix") && md.contains("![mix](mix.png)"));
        assert!(
            md.contains("| SPH | 5.000000e-1 (0.1) | 0: 0.0000e0, 0.1: 5.0000e-1 |"),
            "{md}"
        );
        assert!(md.contains("`--set regions.0.n=[100]`"));
        assert!(md.contains("core_us_per_particle_step = wall_seconds × threads"));
    }

    #[test]
    fn a_failed_run_is_listed_with_its_error_and_its_diagnostics_up_to_the_failure() {
        let d = Diagnostics::parse("t,mix\n0,1\n0.05,0.75\n").unwrap();
        let mut r = report();
        r.failed.push(FailedRun::new(
            "psph",
            "step 9, t = 0.05: negative specific internal energy\n",
            Some(&d),
        ));
        let md = r.markdown();
        assert!(md.contains("## Runs that did not finish"), "{md}");
        assert!(
            md.contains("the diagnostics they wrote before they stopped"),
            "{md}"
        );
        assert!(
            md.contains("- **PSPH**: step 9, t = 0.05: negative specific internal energy\n"),
            "{md}"
        );
        // Its diagnostics row follows the finished runs' rows, labelled as stopped.
        assert!(
            md.contains("| PSPH (stopped) | 7.500000e-1 (0.05) | 0: 1.0000e0, 0.05: 7.5000e-1 |"),
            "{md}"
        );
        let sph_row = md.find("| SPH | 5.0").unwrap();
        assert!(md.find("| PSPH (stopped)").unwrap() > sph_row);
        // The runs' table has no PSPH row.
        assert!(!md.contains("| PSPH | "), "{md}");
        // JSON keeps it; a report written before the field existed still reads.
        let text = serde_json::to_string(&r).unwrap();
        let back: Report = serde_json::from_str(&text).unwrap();
        assert_eq!(back.failed, r.failed);
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v.as_object_mut().unwrap().remove("failed");
        let old: Report = serde_json::from_value(v).unwrap();
        assert!(old.failed.is_empty());
        // Without failures the section is absent.
        assert!(!report().markdown().contains("did not finish"));
    }
}

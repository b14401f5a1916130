//! # compare
//!
//! Runs one scene with several hydro formulations (classic SPH, PSPH, FSISPH) — the same
//! kernel, resolution, viscosity and time-step rules, only `scene.formulation` changes —
//! and writes what is needed to compare them (docs/compare.md):
//!
//! * `DIR/<formulation>/`: each run's own output (`final.csv`, `summary.json`,
//!   `snapshots/`, optional `diagnostics.csv`, see docs/cli.md);
//! * `DIR/<field>.png`: the field at the final time, one labelled panel per formulation
//!   with one shared colour scale and the material boundaries (2-D/3-D), or the profiles
//!   with the exact solution (1-D) — [`render_comparison`];
//! * `DIR/<diagnostic>.png`: one time-series plot per `diagnostics.csv` column, one line
//!   per formulation — [`plot_diagnostics`];
//! * `DIR/report.md` and `DIR/report.json` ([`Report`], schema [`REPORT_SCHEMA`]).
//!
//! The `compare` binary wraps [`compare`] with progress bars and Ctrl-C handling.
//!
//! ```
//! use compare::{CompareOptions, Outcome, Schedule, compare};
//! use sph_io::scene::SceneSource;
//! let text = r#"
//! [scene]
//! name = "doc-compare"
//! dim = 1
//! end_time = 0.01
//! [[materials]]
//! name = "gas"
//! eos = { type = "gamma-law", gamma = 1.4 }
//! [[regions]]
//! material = "gas"
//! shape = { type = "box", lo = [0.0], hi = [1.0] }
//! n = [40]
//! rho = 1.0
//! pressure = 1.0
//! [[boundaries]]
//! type = "reflecting-wall"
//! axis = 0
//! position = 0.0
//! side = "lower"
//! [[boundaries]]
//! type = "reflecting-wall"
//! axis = 0
//! position = 1.0
//! side = "upper"
//! [output]
//! png = false
//! "#;
//! let dir = std::env::temp_dir().join(format!("compare-doc-{}", std::process::id()));
//! let opts = CompareOptions {
//!     formulations: compare::parse_formulations("sph,fsisph").unwrap(),
//!     threads: Some(1),
//!     schedule: Schedule::Sequential,
//!     ..CompareOptions::new(&dir)
//! };
//! let source = SceneSource::new("doc.toml", text, vec![]);
//! let Outcome::Finished { report, failed, .. } = compare(&source, &opts, &|_| None).unwrap()
//! else { panic!("not stopped") };
//! assert!(failed.is_empty());
//! assert_eq!(report.runs.len(), 2);
//! assert_eq!(report.runs[1].label, "FSISPH");
//! assert!(report.runs.iter().all(|r| r.core_us_per_particle_step.unwrap() > 0.0));
//! assert!(dir.join("rho.png").exists() && dir.join("report.json").exists());
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod diagnostics;
pub mod extremes;
mod images;
mod report;
pub mod tradeoff;

pub use diagnostics::{Diagnostics, sample_indices};
pub use images::{
    BOUNDARY_COLOUR, PANEL_MAP_WIDTH, RunState, comparison_image_size, diagnostic_file_name,
    plot_diagnostics, render_comparison,
};
pub use report::{
    COST_DEFINITION, DIAGNOSTIC_SAMPLES, DiagnosticEntry, FailedRun, REPORT_SCHEMA, Report,
    RunEntry, Sample, core_us_per_particle_step,
};

use fsisph_runner::{AnyCheckpoint, ProgressFn, RunError, RunOptions, RunOutcome, SceneEntry};
use sph_io::IoError;
use sph_io::scene::{RENDER_FIELDS, Scene, SceneError, SceneSource};
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use thiserror::Error;

/// The formulations a comparison can run, in their canonical order.
pub const FORMULATIONS: [&str; 3] = ["sph", "psph", "fsisph"];

/// Errors of a comparison. Each displays as one line naming the thing at fault and what is
/// allowed.
#[derive(Debug, Error)]
pub enum CompareError {
    /// A formulation name that is not one of [`FORMULATIONS`].
    #[error(
        "unknown formulation `{0}` in --formulations; allowed: sph, psph, fsisph (comma-separated, e.g. --formulations sph,fsisph)"
    )]
    UnknownFormulation(String),
    /// An empty or repeated entry in `--formulations`.
    #[error(
        "--formulations `{list}`: {message}; allowed: a comma-separated subset of sph, psph, fsisph"
    )]
    BadFormulations {
        /// The list as given.
        list: String,
        /// What is wrong.
        message: String,
    },
    /// A `--problem` that is not a shipped scene.
    #[error("unknown problem `{name}`: no {name}.toml in {searched}; available: {available}")]
    UnknownProblem {
        /// The name given.
        name: String,
        /// The directories searched.
        searched: String,
        /// The shipped scenes' names.
        available: String,
    },
    /// Command-line options that do not go together.
    #[error("{0}")]
    Usage(String),
    /// A `--field` that cannot be drawn.
    #[error(
        "unknown field `{0}` (--field or [output] render_field); allowed: rho, p, u, v, cs, h, mass"
    )]
    UnknownField(String),
    /// A bad thread count.
    #[error("--threads {0}: allowed: 1 or more")]
    BadThreads(usize),
    /// A bad schedule name.
    #[error("unknown schedule `{0}`; allowed: sequential, concurrent")]
    UnknownSchedule(String),
    /// The scene file cannot be read, parsed or validated, or an override is bad.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A run failed (its error names the file and key, or the saved state).
    #[error("{formulation} run: {source}")]
    Run {
        /// The formulation.
        formulation: String,
        /// The runner's error.
        source: RunError,
    },
    /// A run's output file is missing or malformed.
    #[error("{}: {message}", .path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// `--resume` found a checkpoint of a different scene or overrides in a run directory.
    #[error(
        "--resume: {} holds a run of another scene set-up ({found}); allowed: the same scene file and --set overrides as the comparison being resumed, or a fresh --out directory",
        .path.display()
    )]
    ResumeMismatch {
        /// The checkpoint.
        path: PathBuf,
        /// What the checkpoint holds.
        found: String,
    },
    /// A value to be written to the report is not finite.
    #[error("report: {what} is {value}; must be finite")]
    NotFinite {
        /// Which value.
        what: String,
        /// The value.
        value: f64,
    },
    /// Writing an image or report failed.
    #[error("output: {0}")]
    Io(#[from] IoError),
}

impl CompareError {
    /// True for errors caused by the input (arguments, scene, overrides), false for failures
    /// while running or writing (the binary exits with 2 and 1 respectively).
    pub fn is_input_error(&self) -> bool {
        match self {
            CompareError::Run { source, .. } => source.is_input_error(),
            CompareError::File { .. } | CompareError::NotFinite { .. } | CompareError::Io(_) => {
                false
            }
            _ => true,
        }
    }
}

/// Parse a comma-separated formulation list (`"sph,psph,fsisph"`; case and spaces are
/// ignored), keeping the order given.
///
/// ```
/// assert_eq!(compare::parse_formulations(" FSISPH, sph").unwrap(), ["fsisph", "sph"]);
/// assert!(compare::parse_formulations("sph,gadget").is_err());
/// ```
pub fn parse_formulations(list: &str) -> Result<Vec<String>, CompareError> {
    let mut out: Vec<String> = Vec::new();
    for item in list.split(',') {
        let name = item.trim().to_ascii_lowercase();
        if name.is_empty() {
            return Err(CompareError::BadFormulations {
                list: list.into(),
                message: "empty entry".into(),
            });
        }
        if !FORMULATIONS.contains(&name.as_str()) {
            return Err(CompareError::UnknownFormulation(item.trim().into()));
        }
        if out.contains(&name) {
            return Err(CompareError::BadFormulations {
                list: list.into(),
                message: format!("`{name}` is listed twice"),
            });
        }
        out.push(name);
    }
    Ok(out)
}

/// Panel and legend label of a formulation: its name in capitals (`"SPH"`, `"PSPH"`,
/// `"FSISPH"`, as in the paper's figures).
pub fn formulation_label(name: &str) -> String {
    name.to_ascii_uppercase()
}

/// How the runs share the machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Schedule {
    /// One run after another, each with all the threads.
    Sequential,
    /// All runs at once, the threads split between them (the default: measured 1.4–1.5×
    /// faster than sequential for a 16k-particle 2-D scene on 2 cores, docs/compare.md —
    /// one thread per run has no parallel-loop overhead, and the serial set-up, snapshot
    /// and render phases of the runs overlap).
    #[default]
    Concurrent,
}

impl Schedule {
    /// `"sequential"` or `"concurrent"`.
    pub fn name(self) -> &'static str {
        match self {
            Schedule::Sequential => "sequential",
            Schedule::Concurrent => "concurrent",
        }
    }
}

impl fmt::Display for Schedule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Schedule {
    type Err = CompareError;
    fn from_str(s: &str) -> Result<Self, CompareError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "sequential" => Ok(Schedule::Sequential),
            "concurrent" => Ok(Schedule::Concurrent),
            _ => Err(CompareError::UnknownSchedule(s.into())),
        }
    }
}

/// Worker threads of each of `runs` runs out of `total`: all of them for every run when
/// sequential; split as evenly as possible (the first runs get the remainder, and every run
/// at least one, so 3 runs on 2 threads oversubscribe) when concurrent.
///
/// ```
/// use compare::{Schedule, thread_plan};
/// assert_eq!(thread_plan(Schedule::Sequential, 4, 3), [4, 4, 4]);
/// assert_eq!(thread_plan(Schedule::Concurrent, 4, 3), [2, 1, 1]);
/// assert_eq!(thread_plan(Schedule::Concurrent, 2, 3), [1, 1, 1]);
/// ```
pub fn thread_plan(schedule: Schedule, total: usize, runs: usize) -> Vec<usize> {
    let total = total.max(1);
    match schedule {
        Schedule::Sequential => vec![total; runs],
        Schedule::Concurrent => {
            let n = runs.max(1);
            (0..runs)
                .map(|k| (total / n + usize::from(k < total % n)).max(1))
                .collect()
        }
    }
}

/// Scene directories in order of preference: `./scenes`, then the source tree's `scenes/`
/// (as the `fsisph` program finds them).
pub fn scene_dirs() -> Vec<PathBuf> {
    vec![
        PathBuf::from("scenes"),
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes"),
    ]
}

/// The shipped scenes of the first existing directory of `dirs`.
pub fn list_problems(dirs: &[PathBuf]) -> Result<Vec<SceneEntry>, CompareError> {
    let dir = fsisph_runner::find_scene_dir(dirs).ok_or_else(|| CompareError::File {
        path: dirs.first().cloned().unwrap_or_default(),
        message: "no scenes directory found (looked in ./scenes and the source tree)".into(),
    })?;
    fsisph_runner::list_scenes(&dir).map_err(|source| CompareError::Run {
        formulation: "scene listing".into(),
        source,
    })
}

/// `NAME.toml` in the first of `dirs` that has it.
pub fn find_problem(name: &str, dirs: &[PathBuf]) -> Result<PathBuf, CompareError> {
    let file = format!("{name}.toml");
    // A name is a file stem, never a path: `--problem ../x` must not escape scenes/.
    let plain = !name.is_empty() && !name.contains(['/', '\\']) && name != "..";
    if plain && let Some(p) = dirs.iter().map(|d| d.join(&file)).find(|p| p.is_file()) {
        return Ok(p);
    }
    let available = match list_problems(dirs) {
        Ok(list) => list
            .iter()
            .filter_map(|e| e.path.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .collect::<Vec<_>>()
            .join(", "),
        Err(e) => format!("none ({e})"),
    };
    Err(CompareError::UnknownProblem {
        name: name.into(),
        searched: dirs
            .iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(" and "),
        available,
    })
}

/// Default output directory of a comparison: `out/compare/<scene name>`.
pub fn default_out_dir(scene: &Scene) -> PathBuf {
    Path::new("out").join("compare").join(&scene.scene.name)
}

/// Makes the progress callback of one run, given its formulation (`None`: no progress).
pub type ProgressFactory<'a> = &'a (dyn Fn(&str) -> Option<ProgressFn> + Sync);

/// How to compare.
#[derive(Debug, Clone)]
pub struct CompareOptions {
    /// Formulations in the order given ([`parse_formulations`]).
    pub formulations: Vec<String>,
    /// Output directory; run `f` goes to `out_dir/f/`.
    pub out_dir: PathBuf,
    /// Total worker threads (default: one per core).
    pub threads: Option<usize>,
    /// Sequential or concurrent runs.
    pub schedule: Schedule,
    /// Field of the image (default: the scene's `[output] render_field`).
    pub field: Option<String>,
    /// Set (by Ctrl-C) to stop every run; each writes its checkpoint.
    pub stop: Option<Arc<AtomicBool>>,
    /// Do not run: rebuild the images and reports from the run directories already in
    /// `out_dir` (e.g. after resuming stopped runs with `fsisph resume`).
    pub report_only: bool,
    /// Continue an interrupted comparison in `out_dir`: a formulation whose run finished
    /// (its `summary.json` reaches the scene's end time) is kept, one with a
    /// `checkpoint.bin` continues from it (bitwise the run it would have been), the others
    /// start from t = 0.
    pub resume: bool,
}

impl CompareOptions {
    /// All three formulations into `out_dir`, default threads, concurrent, no stop flag.
    pub fn new(out_dir: impl Into<PathBuf>) -> Self {
        Self {
            formulations: FORMULATIONS.iter().map(|s| (*s).to_string()).collect(),
            out_dir: out_dir.into(),
            threads: None,
            schedule: Schedule::default(),
            field: None,
            stop: None,
            report_only: false,
            resume: false,
        }
    }
}

/// What `--resume` does with one formulation's run directory.
#[derive(Debug, Clone, PartialEq)]
pub enum ResumeAction {
    /// The run finished: keep it.
    Keep,
    /// Continue from this checkpoint.
    Continue(PathBuf),
    /// Nothing usable: run from t = 0.
    Fresh,
}

/// Decide what `--resume` does with `dir` (the run directory of formulation `f` for scene
/// `source`): a checkpoint must hold exactly this formulation's scene source (file text and
/// overrides), else the directory belongs to another comparison and this is an error.
pub fn resume_action(
    dir: &Path,
    source: &SceneSource,
    scene: &Scene,
    f: &str,
) -> Result<ResumeAction, CompareError> {
    let ck = dir.join("checkpoint.bin");
    let want = formulation_source(source, f);
    let checkpoint = if ck.is_file() {
        let c = AnyCheckpoint::read(&ck).map_err(|e| CompareError::File {
            path: ck.clone(),
            message: e.to_string(),
        })?;
        let got = c.source();
        if got.text != want.text || got.overrides != want.overrides {
            return Err(CompareError::ResumeMismatch {
                path: ck,
                found: format!("{} with overrides {:?}", got.file, got.overrides),
            });
        }
        Some(ck)
    } else {
        None
    };
    // Finished: the summary of this scene and formulation reaches the end time (the last
    // step lands on it exactly; the relative margin only absorbs its printing).
    let finished = sph_io::read_summary(dir.join("summary.json")).is_ok_and(|s| {
        s.formulation == f
            && s.scene == scene.scene.name
            && s.end_time >= scene.scene.end_time * (1.0 - 1e-12)
    });
    Ok(match (finished, checkpoint) {
        (true, _) => ResumeAction::Keep,
        (false, Some(ck)) => ResumeAction::Continue(ck),
        (false, None) => ResumeAction::Fresh,
    })
}

/// How a comparison ended without error.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// Every run finished or failed; the images and reports cover the finished ones.
    Finished {
        /// The comparison directory.
        dir: PathBuf,
        /// What `report.json` holds (boxed: it is far larger than the other variant).
        report: Box<Report>,
        /// Formulations whose run failed, with the error (the exit code is then 1).
        failed: Vec<(String, String)>,
    },
    /// The stop flag was set: the unfinished runs wrote checkpoints.
    Stopped {
        /// The comparison directory.
        dir: PathBuf,
        /// Formulation → checkpoint to resume from (`fsisph resume PATH`).
        checkpoints: Vec<(String, PathBuf)>,
        /// Formulations that had finished.
        finished: Vec<String>,
    },
}

/// The scene source of formulation `f`: the user's overrides, then `scene.formulation`
/// (last, so it wins over a user `--set scene.formulation=...`).
pub fn formulation_source(source: &SceneSource, formulation: &str) -> SceneSource {
    let mut overrides = source.overrides.clone();
    overrides.push(format!("scene.formulation=\"{formulation}\""));
    SceneSource::new(source.file.clone(), source.text.clone(), overrides)
}

/// Run the formulations `runs` (each with its [`ResumeAction`]: `Fresh` or `Continue`) on
/// `source` into `opts.out_dir/<f>/` with the threads of [`thread_plan`]; returns each run's
/// result in the order given.
pub fn run_formulations(
    source: &SceneSource,
    opts: &CompareOptions,
    runs: &[(String, ResumeAction)],
    progress: ProgressFactory<'_>,
) -> Vec<(String, Result<RunOutcome, RunError>)> {
    let total = opts.threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let plan = thread_plan(opts.schedule, total, runs.len());
    let jobs: Vec<(String, SceneSource, RunOptions, Option<PathBuf>)> = runs
        .iter()
        .zip(plan)
        .map(|((f, action), threads)| {
            let run_opts = RunOptions {
                out_dir: Some(opts.out_dir.join(f)),
                threads: Some(threads),
                progress: progress(f),
                stop: opts.stop.clone(),
            };
            let from = match action {
                ResumeAction::Continue(ck) => Some(ck.clone()),
                _ => None,
            };
            (f.clone(), formulation_source(source, f), run_opts, from)
        })
        .collect();
    let go = |src: &SceneSource, o: RunOptions, from: Option<PathBuf>| match from {
        Some(ck) => fsisph_runner::resume(&ck, o),
        None => fsisph_runner::run(src, o),
    };
    match opts.schedule {
        // After a stop, later runs still start and checkpoint at once, so that every
        // formulation can be resumed the same way.
        Schedule::Sequential => jobs
            .into_iter()
            .map(|(f, src, o, from)| {
                let r = go(&src, o, from);
                (f, r)
            })
            .collect(),
        Schedule::Concurrent => std::thread::scope(|s| {
            let go = &go;
            let handles: Vec<_> = jobs
                .into_iter()
                .map(|(f, src, o, from)| (f, s.spawn(move || go(&src, o, from))))
                .collect();
            handles
                .into_iter()
                .map(|(f, h)| {
                    let r = h.join().unwrap_or_else(|_| {
                        Err(RunError::Threads(format!("the {f} run's thread panicked")))
                    });
                    (f, r)
                })
                .collect()
        }),
    }
}

/// The field to draw: `field`, else the scene's `[output] render_field`; checked against
/// the drawable fields.
pub fn resolve_field(scene: &Scene, field: Option<&str>) -> Result<String, CompareError> {
    let f = field.unwrap_or(&scene.output.render_field);
    if RENDER_FIELDS.contains(&f) {
        Ok(f.to_string())
    } else {
        Err(CompareError::UnknownField(f.to_string()))
    }
}

/// Read the finished runs `formulations` from `dir/<f>/` and write the comparison into
/// `dir`: `<field>.png`, one plot per diagnostic, `report.md` and `report.json`. The runs
/// in `failed` (formulation, error) are listed with their error, and the diagnostics a run
/// wrote before it stopped are plotted beside the others.
pub fn analyse(
    source: &SceneSource,
    scene: &Scene,
    dir: &Path,
    formulations: &[String],
    failed: &[(String, String)],
    field: &str,
    schedule: Schedule,
) -> Result<Report, CompareError> {
    let mut entries = Vec::new();
    let mut states = Vec::new();
    let mut diags = Vec::new();
    for f in formulations {
        let run_dir = dir.join(f);
        let summary_path = run_dir.join("summary.json");
        let summary = sph_io::read_summary(&summary_path).map_err(|e| CompareError::File {
            path: summary_path.clone(),
            // The path is already the error's prefix: give only the OS error once.
            message: match e {
                IoError::Io { source, .. } => {
                    format!("{source} (run the comparison without --report-only first)")
                }
                e => format!("{e} (run the comparison without --report-only first)"),
            },
        })?;
        if summary.formulation != *f {
            return Err(CompareError::File {
                path: summary_path,
                message: format!(
                    "written by a `{}` run, expected `{f}` (a stale or foreign directory)",
                    summary.formulation
                ),
            });
        }
        let d = Diagnostics::read(&run_dir.join("diagnostics.csv"))?;
        entries.push(RunEntry::new(&summary, d.as_ref()));
        let state = fsisph_runner::read_state_csv(&run_dir.join("final.csv")).map_err(|e| {
            CompareError::File {
                path: run_dir.join("final.csv"),
                message: e.to_string(),
            }
        })?;
        states.push(RunState {
            label: formulation_label(f),
            state,
        });
        diags.push((formulation_label(f), d));
    }
    let mut failed_runs = Vec::new();
    for (f, error) in failed {
        let run_dir = dir.join(f);
        let d = if stopped_in(&run_dir, error) {
            Diagnostics::read(&run_dir.join("diagnostics.csv"))?
        } else {
            None
        };
        let run = FailedRun::new(f, error, d.as_ref());
        diags.push((run.curve_label(), d));
        failed_runs.push(run);
    }
    let t_end = entries.first().map_or(scene.scene.end_time, |e| e.end_time);
    let mut notes = Vec::new();
    let exact = if scene.scene.dim == 1 {
        exact_curve(scene, &states, field, t_end)
    } else {
        None
    };
    if scene.scene.dim == 1 && scene.exact.is_some() && exact.is_none() {
        notes.push(format!(
            "the exact solution has no `{field}` curve; the profile shows the particles only"
        ));
    }
    let field_file = format!("{field}.png");
    // Four significant digits whatever the unit system (SI runs end at ~1e-4 s).
    let t_text = if t_end != 0.0 && !(1e-2..1e4).contains(&t_end.abs()) {
        format!("{t_end:.4e}")
    } else {
        format!("{t_end:.4}")
    };
    let title = format!("{}: {field} at t = {t_text}", scene.scene.name);
    let domain =
        fsisph_runner::scene_domain(scene, &source.file).map_err(|e| CompareError::Run {
            formulation: "all".into(),
            source: e,
        })?;
    render_comparison(
        &dir.join(&field_file),
        &states,
        field,
        scene.kernel.kind,
        &title,
        exact.as_deref(),
        domain.as_ref(),
    )?;
    let reserved = [field, "report"];
    let diagnostic_images = plot_diagnostics(
        dir,
        &scene.scene.name,
        &diags,
        &reserved,
        &scene.output.references,
    )?;
    if diags.iter().all(|(_, d)| d.is_none()) {
        notes.push("no run wrote diagnostics.csv; no diagnostics plots".into());
    }
    let report = Report {
        schema: REPORT_SCHEMA.into(),
        scene: scene.scene.name.clone(),
        scene_file: source.file.clone(),
        overrides: source.overrides.clone(),
        dimension: scene.scene.dim,
        field: field.into(),
        schedule: schedule.name().into(),
        cost_definition: COST_DEFINITION.into(),
        runs: entries,
        field_image: Some(field_file),
        diagnostic_images,
        notes,
        failed: failed_runs,
    };
    report.write_json(&dir.join("report.json"))?;
    report.write_markdown(&dir.join("report.md"))?;
    Ok(report)
}

/// True when the run in `run_dir` stopped with `error` there: its `error.txt` (written when a
/// simulation fails, removed when a run starts) is part of the error. A run rejected before it
/// started leaves no `error.txt`, and whatever diagnostics its directory holds are an earlier
/// run's.
fn stopped_in(run_dir: &Path, error: &str) -> bool {
    std::fs::read_to_string(run_dir.join("error.txt"))
        .is_ok_and(|t| !t.trim().is_empty() && error.contains(t.trim()))
}

/// Split `formulations` of an earlier comparison in `dir` into the finished runs (with a
/// `summary.json`, or without one and without an `error.txt`: analysing those names the
/// missing file) and the runs that stopped with an error (`error.txt`, no `summary.json`).
fn finished_and_stopped(
    dir: &Path,
    formulations: &[String],
) -> (Vec<String>, Vec<(String, String)>) {
    let mut finished = Vec::new();
    let mut stopped = Vec::new();
    for f in formulations {
        let run_dir = dir.join(f);
        let error = (!run_dir.join("summary.json").exists())
            .then(|| std::fs::read_to_string(run_dir.join("error.txt")).ok())
            .flatten();
        match error {
            Some(e) => stopped.push((f.clone(), e.trim().to_string())),
            None => finished.push(f.clone()),
        }
    }
    (finished, stopped)
}

/// The exact curve of `field` over the particles' extent at `t`, for a 1-D scene with an
/// `[exact]` solution that has the field (the runner's own sampler).
fn exact_curve(scene: &Scene, states: &[RunState], field: &str, t: f64) -> Option<Vec<(f64, f64)>> {
    let spec = scene.exact.as_ref()?;
    let exact = fsisph_runner::Exact::new(spec, 1).ok()?;
    let xs = states.iter().flat_map(|s| s.state.pos.iter().map(|p| p[0]));
    let (a, b) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    // No particles (a = ∞) or all at one x: nothing to draw a curve over.
    if !a.is_finite() || a >= b {
        return None;
    }
    fsisph_runner::curve(&exact, field, a, b, t, 1000)
}

/// Validate the scene and options, run every formulation (unless `report_only`) and write
/// the comparison. A run that fails is reported in [`Outcome::Finished::failed`] and left
/// out of the comparison; if none finished, its error is returned.
pub fn compare(
    source: &SceneSource,
    opts: &CompareOptions,
    progress: ProgressFactory<'_>,
) -> Result<Outcome, CompareError> {
    if opts.threads == Some(0) {
        return Err(CompareError::BadThreads(0));
    }
    if opts.formulations.is_empty() {
        return Err(CompareError::BadFormulations {
            list: String::new(),
            message: "empty".into(),
        });
    }
    let scene = source.parse()?;
    let field = resolve_field(&scene, opts.field.as_deref())?;
    let dir = opts.out_dir.clone();
    if opts.report_only {
        // The runs were made earlier: keep the schedule their report recorded (the flag's
        // default would mislabel a sequential comparison as concurrent).
        let schedule = std::fs::read_to_string(dir.join("report.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<Report>(&t).ok())
            .and_then(|r| r.schedule.parse().ok())
            .unwrap_or(opts.schedule);
        let (finished, stopped) = finished_and_stopped(&dir, &opts.formulations);
        if finished.is_empty() {
            let (f, error) = &stopped[0];
            return Err(CompareError::File {
                path: dir.join(f).join("error.txt"),
                message: format!("no formulation finished; the {f} run stopped: {error}"),
            });
        }
        let report = analyse(source, &scene, &dir, &finished, &stopped, &field, schedule)?;
        return Ok(Outcome::Finished {
            dir,
            report: Box::new(report),
            failed: stopped,
        });
    }
    let mut runs = Vec::new();
    let mut kept = Vec::new();
    for f in &opts.formulations {
        let action = if opts.resume {
            resume_action(&dir.join(f), source, &scene, f)?
        } else {
            ResumeAction::Fresh
        };
        if action == ResumeAction::Keep {
            kept.push(f.clone());
        } else {
            runs.push((f.clone(), action));
        }
    }
    let results = run_formulations(source, opts, &runs, progress);
    let mut done = kept;
    let mut checkpoints = Vec::new();
    let mut failed = Vec::new();
    for (f, r) in results {
        match r {
            Ok(RunOutcome::Finished(_)) => done.push(f),
            Ok(RunOutcome::Stopped { checkpoint, .. }) => checkpoints.push((f, checkpoint)),
            Err(source) => failed.push((f, source)),
        }
    }
    // In the order of --formulations, kept (--resume) and new runs alike.
    let finished: Vec<String> = opts
        .formulations
        .iter()
        .filter(|f| done.contains(f))
        .cloned()
        .collect();
    if !checkpoints.is_empty() {
        return Ok(Outcome::Stopped {
            dir,
            checkpoints,
            finished,
        });
    }
    if finished.is_empty() && !failed.is_empty() {
        let (formulation, source) = failed.swap_remove(0);
        return Err(CompareError::Run {
            formulation,
            source,
        });
    }
    let failed: Vec<(String, String)> = failed
        .into_iter()
        .map(|(f, e)| (f, e.to_string()))
        .collect();
    let report = analyse(
        source,
        &scene,
        &dir,
        &finished,
        &failed,
        &field,
        opts.schedule,
    )?;
    Ok(Outcome::Finished {
        dir,
        report: Box::new(report),
        failed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formulation_lists_are_checked() {
        assert_eq!(parse_formulations("sph,psph,fsisph").unwrap(), FORMULATIONS);
        let e = parse_formulations("sph,gasoline").unwrap_err();
        assert!(e.to_string().contains("`gasoline`") && e.is_input_error());
        assert!(e.to_string().contains("allowed: sph, psph, fsisph"));
        let e = parse_formulations("sph,,psph").unwrap_err().to_string();
        assert!(e.contains("empty entry"), "{e}");
        let e = parse_formulations("sph,SPH").unwrap_err().to_string();
        assert!(e.contains("`sph` is listed twice"), "{e}");
        assert_eq!(formulation_label("psph"), "PSPH");
    }

    #[test]
    fn schedules_parse_and_split_threads() {
        assert_eq!(
            "Concurrent".parse::<Schedule>().unwrap(),
            Schedule::Concurrent
        );
        let e = "parallel".parse::<Schedule>().unwrap_err().to_string();
        assert!(e.contains("`parallel`") && e.contains("sequential, concurrent"));
        assert_eq!(thread_plan(Schedule::Concurrent, 7, 3), [3, 2, 2]);
        assert_eq!(thread_plan(Schedule::Concurrent, 0, 2), [1, 1]);
        assert_eq!(thread_plan(Schedule::Sequential, 0, 2), [1, 1]);
        let plan = thread_plan(Schedule::Concurrent, 16, 3);
        assert_eq!(plan.iter().sum::<usize>(), 16);
    }

    #[test]
    fn problems_are_found_and_unknown_ones_list_the_shipped_scenes() {
        let dirs = scene_dirs();
        let sod = find_problem("sod", &dirs).unwrap();
        assert!(sod.ends_with("sod.toml"));
        let e = find_problem("no-such-problem", &dirs)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown problem `no-such-problem`"), "{e}");
        assert!(e.contains("sod") && e.contains("sedov-2d"), "{e}");
        assert!(find_problem("../scenes/sod", &dirs).is_err());
    }

    #[test]
    fn formulation_override_comes_last() {
        let s = SceneSource::new("a.toml", "x", vec!["scene.formulation=\"psph\"".into()]);
        let f = formulation_source(&s, "fsisph");
        assert_eq!(f.overrides.last().unwrap(), "scene.formulation=\"fsisph\"");
        assert_eq!(f.overrides.len(), 2);
    }
}

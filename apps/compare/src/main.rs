//! # compare
//!
//! Runs one scene with SPH, PSPH and FSISPH and writes the comparison (docs/compare.md):
//!
//! ```text
//! compare [SCENE.toml | --problem NAME] [--formulations sph,psph,fsisph] [--set key=value ...]
//!         [--out DIR] [--threads N] [--schedule sequential|concurrent] [--field rho]
//!         [--report-only | --resume]
//! compare --list
//! compare --extremes [--quick] [--formulations ...] [--out DIR] [--threads N]
//! compare --tradeoff [--quick] [--max-particles N] [--formulations ...] [--out DIR] [--threads N]
//! ```
//!
//! With no scene it runs `--problem kh-mcnally --set setup.n=96` (under 5 minutes). Exit codes: 0 success (or a clean stop by
//! Ctrl-C, with the commands to resume), 2 bad input (one line naming it and what is
//! allowed), 1 a run or the output failed.

use clap::Parser;
use compare::{
    CompareError, CompareOptions, Outcome, Schedule, compare, default_out_dir, find_problem,
    formulation_label, list_problems, parse_formulations, scene_dirs,
};
use fsisph_runner::{Progress, ProgressFn};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use sph_io::scene::SceneSource;
use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The problem run when neither a scene nor `--problem` is given.
const DEFAULT_PROBLEM: &str = "kh-mcnally";
/// The no-argument default runs the McNally KH at 96² (not the scene's 128²) so that the
/// three formulations finish in under 5 minutes on 2 cores: measured 2026-12-13, 128² takes
/// 5 min 41 s concurrent / 6 min 01 s sequential, 96² about 0.42 of that (docs/compare.md).
const DEFAULT_OVERRIDE: &str = "setup.n=96";

#[derive(Parser)]
#[command(
    name = "compare",
    version,
    about = "Run one scene with SPH, PSPH and FSISPH and compare them side by side"
)]
struct Cli {
    /// The scene (TOML; see docs/scenes.md). Default: --problem kh-mcnally.
    #[arg(conflicts_with = "problem")]
    scene: Option<PathBuf>,
    /// A shipped scene by name (scenes/NAME.toml; see --list).
    #[arg(long)]
    problem: Option<String>,
    /// List the shipped scenes and exit.
    #[arg(long)]
    list: bool,
    /// Formulations to run, comma-separated.
    #[arg(long, default_value = "sph,psph,fsisph")]
    formulations: String,
    /// Override a scene value for every run, e.g. `--set regions.0.n=[100]` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output directory (default out/compare/<scene name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Total worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// concurrent: side by side, threads split (default; faster on 2 cores, see
    /// docs/compare.md); sequential: one run after another with all threads.
    #[arg(long, default_value = "concurrent")]
    schedule: String,
    /// Field of the image: rho, p, u, v, cs, h, mass (default: the scene's render_field).
    #[arg(long)]
    field: Option<String>,
    /// Do not run; rebuild images and reports from the run directories in the output
    /// directory (e.g. after `fsisph resume` of stopped runs).
    #[arg(long, conflicts_with = "resume")]
    report_only: bool,
    /// Continue an interrupted comparison in the output directory: finished runs are kept,
    /// runs with a checkpoint continue from it, the others start (same scene and --set
    /// overrides required). With `[output] checkpoint_wall_seconds` a killed comparison
    /// loses at most that much work.
    #[arg(long)]
    resume: bool,
    /// Run the stability-at-the-extremes cases (scenes/extremes/, docs/results/extremes.md)
    /// for each formulation and write DIR/extremes.md and DIR/extremes.json (default DIR
    /// out/extremes); --threads runs that many cases at a time.
    #[arg(long, conflicts_with_all = ["scene", "problem", "report_only", "resume"])]
    extremes: bool,
    /// With --extremes: the CI-sized variants (fewer particles, shorter times); with
    /// --tradeoff: the smallest rung of each problem with the default kernel only.
    #[arg(long)]
    quick: bool,
    /// Run the speed/accuracy ladders (docs/results/tradeoff.md) and write DIR/tradeoff.md,
    /// DIR/tradeoff.json and DIR/pareto-<problem>.png (default DIR out/tradeoff); runs
    /// already in DIR with the same settings are reused. --threads: threads per run
    /// (default 2).
    #[arg(long, conflicts_with_all = ["scene", "problem", "report_only", "resume", "extremes"])]
    tradeoff: bool,
    /// With --tradeoff: skip rungs with more particles than this.
    #[arg(long, requires = "tradeoff")]
    max_particles: Option<usize>,
}

/// The first scene directory (docs/compare.md) that holds `entry` (the shipped scenes:
/// `sod.toml`; the extreme cases: `extremes`).
fn scene_dir_with(entry: &str) -> Result<PathBuf, CompareError> {
    scene_dirs()
        .into_iter()
        .find(|d| d.join(entry).exists())
        .ok_or_else(|| CompareError::UnknownProblem {
            name: entry.into(),
            searched: scene_dirs()
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            available: format!("a scenes/ directory with {entry} in it"),
        })
}

/// `compare --tradeoff`: run the ladders, write the table and the Pareto plots.
fn run_tradeoff_cmd(cli: &Cli) -> Result<ExitCode, CompareError> {
    use compare::tradeoff::{TradeoffOptions, markdown, pareto_plot, problems, run_tradeoff};
    let formulations = parse_formulations(&cli.formulations)?;
    let dir = scene_dir_with("sod.toml")?;
    let out = cli
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/tradeoff"));
    let opts = TradeoffOptions {
        formulations,
        threads: cli.threads.unwrap_or(2),
        max_particles: cli.max_particles.unwrap_or(0),
        quick: cli.quick,
    };
    let log = |r: &compare::tradeoff::Row| {
        eprintln!(
            "{:>15} {:>12} {:>8} {:>6}: {} particles, {} steps, {:.2} s, error {:.4e}{}",
            r.problem,
            r.kernel,
            r.resolution,
            r.formulation,
            r.particles,
            r.steps,
            r.wall_seconds,
            r.error,
            r.failure
                .as_ref()
                .map_or(String::new(), |f| format!(" (not measured: {f})"))
        );
    };
    let list = problems();
    let (rows, skipped) = run_tradeoff(&list, &dir, &out, &opts, &log);
    std::fs::create_dir_all(&out).map_err(|e| CompareError::File {
        path: out.clone(),
        message: e.to_string(),
    })?;
    for p in &list {
        if rows
            .iter()
            .any(|r| r.problem == p.name && r.failure.is_none())
        {
            pareto_plot(&rows, p, &out.join(format!("pareto-{}.png", p.name)))?;
        }
    }
    let mut command = String::from("compare --tradeoff");
    if cli.quick {
        command.push_str(" --quick");
    }
    if let Some(m) = cli.max_particles {
        command.push_str(&format!(" --max-particles {m}"));
    }
    let mut md = markdown(&rows, &skipped, &command);
    md.push_str("\n## The cheapest run reaching each target\n\n");
    md.push_str(&compare::tradeoff::recommendations(&rows, &list));
    sph_io::atomic_write(out.join("tradeoff.md"), |w| w.write_all(md.as_bytes()))?;
    let json = serde_json::to_string_pretty(&rows).map_err(|e| CompareError::File {
        path: out.join("tradeoff.json"),
        message: e.to_string(),
    })?;
    sph_io::atomic_write(out.join("tradeoff.json"), |w| w.write_all(json.as_bytes()))?;
    println!("{md}");
    println!("results in {}", out.join("tradeoff.md").display());
    Ok(
        if rows
            .iter()
            .any(|r| r.failure.is_some() && !r.not_applicable)
        {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        },
    )
}

/// `compare --extremes`: run every case, print a line per run, write the tables.
fn run_extremes(cli: &Cli) -> Result<ExitCode, CompareError> {
    use compare::extremes::{CASES, markdown, run_all};
    let formulations = parse_formulations(&cli.formulations)?;
    let dir = scene_dir_with("extremes")?;
    let out = cli
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/extremes"));
    let workers = cli.threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let log = |r: &compare::extremes::CaseResult| {
        eprintln!(
            "{:>14} {:>6}: {}{}",
            r.case,
            r.formulation,
            r.verdict.word(),
            r.steps.map_or(String::new(), |s| format!(" ({s} steps)"))
        );
    };
    let results = run_all(CASES, &formulations, &dir, cli.quick, &out, workers, &log);
    let mut command = String::from("compare --extremes");
    if cli.quick {
        command.push_str(" --quick");
    }
    let md = markdown(&results, cli.quick, &command);
    let md_path = out.join("extremes.md");
    sph_io::atomic_write(&md_path, |w| w.write_all(md.as_bytes()))?;
    let json = serde_json::to_string_pretty(&results).map_err(|e| CompareError::File {
        path: out.join("extremes.json"),
        message: e.to_string(),
    })?;
    sph_io::atomic_write(out.join("extremes.json"), |w| w.write_all(json.as_bytes()))?;
    println!("{md}");
    println!("results in {}", md_path.display());
    let broken = results
        .iter()
        .any(|r| matches!(r.verdict, compare::extremes::Verdict::Failed { .. }));
    Ok(if broken {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// One bar per formulation on stderr (hidden when stderr is not a terminal).
fn progress_bars(formulations: &[String]) -> (MultiProgress, BTreeMap<String, ProgressBar>) {
    let target = if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let multi = MultiProgress::with_draw_target(target);
    let style = ProgressStyle::with_template(
        "{prefix:>7} {bar:30} {msg} [{elapsed_precise} < {eta_precise}]",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    let bars = formulations
        .iter()
        .map(|f| {
            let bar = multi.add(ProgressBar::new(1000));
            bar.set_style(style.clone());
            bar.set_prefix(formulation_label(f));
            bar.set_message("waiting");
            (f.clone(), bar)
        })
        .collect();
    (multi, bars)
}

fn progress_fn(bar: ProgressBar) -> ProgressFn {
    let mut started = false;
    Box::new(move |p: &Progress| {
        if !started {
            // A sequential run waits for the earlier ones: time and ETA start with it.
            bar.reset();
            started = true;
        }
        let frac = if p.end_time > 0.0 {
            p.time / p.end_time
        } else {
            1.0
        };
        bar.set_position((1000.0 * frac).round().clamp(0.0, 1000.0) as u64);
        bar.set_message(format!(
            "t {:.4e}/{:.4e} step {} dt {:.3e}",
            p.time, p.end_time, p.step, p.dt
        ));
    })
}

fn scene_source(cli: &Cli) -> Result<SceneSource, CompareError> {
    let path = match (&cli.scene, &cli.problem) {
        (Some(p), _) => p.clone(),
        (None, Some(name)) => find_problem(name, &scene_dirs())?,
        (None, None) => {
            eprintln!(
                "no scene given: running the default, {DEFAULT_PROBLEM} with {DEFAULT_OVERRIDE} \
                 (McNally Kelvin-Helmholtz at 96^2 to t = 1.5, about 3 minutes on 2 cores; \
                 `compare --problem {DEFAULT_PROBLEM}` runs the scene's 128^2)"
            );
            let path = find_problem(DEFAULT_PROBLEM, &scene_dirs())?;
            let mut sets = vec![DEFAULT_OVERRIDE.to_string()];
            sets.extend(cli.set.iter().cloned());
            return Ok(SceneSource::read(&path, sets)?);
        }
    };
    Ok(SceneSource::read(&path, cli.set.clone())?)
}

fn run(cli: Cli) -> Result<ExitCode, CompareError> {
    if cli.list {
        for e in list_problems(&scene_dirs())? {
            let stem = e
                .path
                .file_stem()
                .map_or(String::new(), |s| s.to_string_lossy().into_owned());
            println!("{stem:<24} {}", e.description);
        }
        return Ok(ExitCode::SUCCESS);
    }
    if cli.quick && !cli.extremes && !cli.tradeoff {
        return Err(CompareError::Usage(
            "--quick needs --extremes or --tradeoff (allowed: compare --extremes --quick, compare --tradeoff --quick)".into(),
        ));
    }
    if cli.extremes {
        return run_extremes(&cli);
    }
    if cli.tradeoff {
        return run_tradeoff_cmd(&cli);
    }
    let formulations = parse_formulations(&cli.formulations)?;
    let schedule: Schedule = cli.schedule.parse()?;
    let source = scene_source(&cli)?;
    let scene = source.parse()?;
    let out = cli.out.clone().unwrap_or_else(|| default_out_dir(&scene));
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // Without a handler Ctrl-C would kill the runs without checkpoints; a failure to install
    // one is reported but does not stop the comparison.
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)) {
        eprintln!("warning: Ctrl-C handler not installed ({e}); Ctrl-C will not checkpoint");
    }
    let (multi, bars) = progress_bars(&formulations);
    // Not a terminal (nohup, a batch job): a line per run every minute instead of the
    // hidden bars.
    let terminal = std::io::stderr().is_terminal();
    let factory = |f: &str| {
        if terminal {
            bars.get(f).map(|b| progress_fn(b.clone()))
        } else {
            Some(fsisph_runner::log_lines(formulation_label(f), 60.0))
        }
    };
    let opts = CompareOptions {
        formulations,
        out_dir: out,
        threads: cli.threads,
        schedule,
        field: cli.field.clone(),
        stop: Some(stop),
        report_only: cli.report_only,
        resume: cli.resume,
    };
    let outcome = compare(&source, &opts, &factory);
    for b in bars.values() {
        b.finish_and_clear();
    }
    let _ = multi.clear();
    match outcome? {
        Outcome::Finished {
            dir,
            report,
            failed,
        } => {
            for r in &report.runs {
                let cost = r
                    .core_us_per_particle_step
                    .map_or("n/a".into(), |c| format!("{c:.3}"));
                println!(
                    "{:>7}: {} particles, {} steps, {:.2} s on {} threads, {cost} core-us/particle-step, dE/E {:.2e}",
                    r.label,
                    r.particles,
                    r.steps,
                    r.wall_seconds,
                    r.threads,
                    r.energy_error_relative
                );
            }
            for n in &report.notes {
                println!("note: {n}");
            }
            for (f, e) in &failed {
                eprintln!("error: {f} run failed: {e}");
            }
            println!("results in {}", dir.display());
            if let Some(img) = &report.field_image {
                println!("  image  {}", dir.join(img).display());
            }
            println!("  report {}", dir.join("report.md").display());
            Ok(if failed.is_empty() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        Outcome::Stopped {
            dir,
            checkpoints,
            finished,
        } => {
            println!("stopped; state saved in {}", dir.display());
            for f in &finished {
                println!("  {f}: finished");
            }
            for (f, ck) in &checkpoints {
                println!("  {f}: resume with: fsisph resume {}", ck.display());
            }
            let scene_arg = source.file.clone();
            let sets: String = source
                .overrides
                .iter()
                .map(|s| format!(" --set '{s}'"))
                .collect();
            println!(
                "or continue them all and write the comparison with: compare {scene_arg}{sets} --formulations {} --out {} --resume",
                opts.formulations.join(","),
                dir.display()
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn main() -> ExitCode {
    // Freed per-step arrays go back to the system (docs/performance.md, "allocator").
    fsisph_runner::release_large_blocks();
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            if e.is_input_error() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

//! # fsisph
//!
//! The command-line program of the fsisph project (docs/cli.md):
//!
//! ```text
//! fsisph run SCENE.toml [--out DIR] [--formulation sph|psph|fsisph] [--set key=value ...] [--threads N]
//! fsisph resume CHECKPOINT [--out DIR] [--threads N]
//! fsisph render SNAPSHOT --field rho [--scene SCENE.toml] [--out PNG]
//! fsisph scenes
//! ```
//!
//! Exit codes: 0 success (or a clean stop by Ctrl-C, with a message saying how to resume),
//! 2 bad input (scene, overrides, files; one line naming the file, key and allowed range),
//! 1 simulation or output failure.

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use fsisph_runner::{
    Progress, RunError, RunOptions, RunOutcome, RunReport, list_scenes, render_file, resume, run,
};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sph_io::scene::SceneSource;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Parser)]
#[command(
    name = "fsisph",
    version,
    about = "SPH for dissimilar materials: run, resume and render scenes"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum FormulationArg {
    Sph,
    Psph,
    Fsisph,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene file from t = 0.
    Run {
        /// The scene (TOML; see docs/scenes.md).
        scene: PathBuf,
        /// Output directory (default out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override `scene.formulation`.
        #[arg(long, value_enum)]
        formulation: Option<FormulationArg>,
        /// Override a scene value, e.g. `--set regions.0.n=[100]` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Continue a run from its checkpoint.
    Resume {
        /// The checkpoint (DIR/checkpoint.bin).
        checkpoint: PathBuf,
        /// Output directory (default: the checkpoint's directory).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Render a field of a CSV state (final.csv, a CSV snapshot) or of a checkpoint to PNG.
    Render {
        /// The state: a CSV (final.csv), a VTU snapshot or a checkpoint.
        snapshot: PathBuf,
        /// The scene that made a CSV or VTU state, for its box (periodic images) and kernel
        /// (a checkpoint carries its own).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Field: rho, p, u, v, cs, h, mass.
        #[arg(long, default_value = "rho")]
        field: String,
        /// Output PNG (default: next to the input, `<stem>_<field>.png`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List the shipped scenes with their descriptions.
    Scenes,
}

/// Scene directories in order of preference: ./scenes, then the repository's scenes/.
fn scene_dirs() -> Vec<PathBuf> {
    vec![
        PathBuf::from("scenes"),
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes"),
    ]
}

/// A progress bar on stderr (hidden when stderr is not a terminal) and a stop flag set by
/// Ctrl-C / SIGTERM.
fn run_options(
    out: Option<PathBuf>,
    threads: Option<usize>,
) -> anyhow::Result<(RunOptions, ProgressBar)> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
        .context("installing the Ctrl-C handler")?;
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} t {msg} [{elapsed_precise} < {eta_precise}]")
            .expect("static template"),
    );
    let b = bar.clone();
    // Not a terminal (nohup, a batch job): a line every minute instead of the hidden bar.
    let progress: fsisph_runner::ProgressFn = if std::io::stderr().is_terminal() {
        Box::new(move |p: &Progress| {
            b.set_position((1000.0 * p.time / p.end_time).round().clamp(0.0, 1000.0) as u64);
            b.set_message(format!(
                "{:.4e} / {:.4e}  step {}  dt {:.3e}",
                p.time, p.end_time, p.step, p.dt
            ));
        })
    } else {
        fsisph_runner::log_lines("run", 60.0)
    };
    Ok((
        RunOptions {
            out_dir: out,
            threads,
            progress: Some(progress),
            stop: Some(stop),
        },
        bar,
    ))
}

fn report(outcome: RunOutcome) {
    match outcome {
        RunOutcome::Finished(RunReport {
            out_dir,
            summary,
            l1,
            png,
            ..
        }) => {
            println!("results in {}", out_dir.display());
            println!(
                "  steps {}  wall {:.2} s  particles {}  particle-steps/s {:.3e}",
                summary.steps,
                summary.wall_seconds,
                summary.particles,
                summary.particle_steps_per_second
            );
            println!(
                "  energy error {:.3e}  momentum error {:.3e}",
                summary.energy_error_relative, summary.momentum_error
            );
            let limits: Vec<String> = summary
                .extra
                .iter()
                .filter_map(|(k, v)| {
                    let name = k.strip_prefix("dt_limit_")?.strip_suffix("_steps")?;
                    Some(format!("{} {v}", name.replace('_', " ")))
                })
                .collect();
            if !limits.is_empty() {
                println!("  steps limited by: {}", limits.join(", "));
            }
            if let Some(&r) = summary.extra.get("retried_steps").filter(|&&r| r > 0.0) {
                println!("  step attempts rejected and retried with half the step: {r}");
            }
            if !l1.is_empty() {
                let parts: Vec<String> = l1.iter().map(|(k, v)| format!("{k} {v:.5}")).collect();
                println!("  vs exact: {}", parts.join("  "));
            }
            if let Some(p) = png {
                println!("  image {}", p.display());
            }
        }
        RunOutcome::Stopped {
            checkpoint,
            time,
            steps,
        } => {
            println!(
                "stopped at t = {time:.6e} after {steps} steps; state saved to {}",
                checkpoint.display()
            );
            println!("resume with: fsisph resume {}", checkpoint.display());
        }
    }
}

fn main() -> ExitCode {
    // Freed per-step arrays go back to the system (docs/performance.md, "allocator").
    fsisph_runner::release_large_blocks();
    let cli = Cli::parse();
    let result: Result<(), RunError> = (|| {
        match cli.command {
            Command::Run {
                scene,
                out,
                formulation,
                mut set,
                threads,
            } => {
                if let Some(f) = formulation {
                    let name = match f {
                        FormulationArg::Sph => "sph",
                        FormulationArg::Psph => "psph",
                        FormulationArg::Fsisph => "fsisph",
                    };
                    set.push(format!("scene.formulation=\"{name}\""));
                }
                let source = SceneSource::read(&scene, set)?;
                let (opts, bar) = run_options(out, threads).map_err(setup_error)?;
                let outcome = run(&source, opts);
                bar.finish_and_clear();
                report(outcome?);
            }
            Command::Resume {
                checkpoint,
                out,
                threads,
            } => {
                let (opts, bar) = run_options(out, threads).map_err(setup_error)?;
                let outcome = resume(&checkpoint, opts);
                bar.finish_and_clear();
                report(outcome?);
            }
            Command::Render {
                snapshot,
                scene,
                field,
                out,
            } => {
                let out = out.unwrap_or_else(|| {
                    let stem = snapshot
                        .file_stem()
                        .map_or("state".into(), |s| s.to_string_lossy().into_owned());
                    snapshot.with_file_name(format!("{stem}_{field}.png"))
                });
                render_file(&snapshot, &field, &out, scene.as_deref())?;
                println!("wrote {}", out.display());
            }
            Command::Scenes => {
                let dirs = scene_dirs();
                let dir =
                    fsisph_runner::find_scene_dir(&dirs).ok_or_else(|| RunError::BadFile {
                        path: dirs[0].clone(),
                        message:
                            "no scenes directory found (looked in ./scenes and the source tree)"
                                .into(),
                    })?;
                for e in list_scenes(&dir)? {
                    println!(
                        "{:<24} {}",
                        e.path
                            .file_name()
                            .map_or(String::new(), |f| f.to_string_lossy().into_owned()),
                        e.description
                    );
                }
            }
        }
        Ok(())
    })();
    match result {
        Ok(()) => ExitCode::SUCCESS,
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

fn setup_error(e: anyhow::Error) -> RunError {
    RunError::Threads(format!("{e:#}"))
}

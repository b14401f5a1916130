//! Speed against accuracy (issue 7): each formulation × problem × resolution (and, for Sod
//! and the McNally KH, each kernel) is run with the shipped scene, and its wall time, cost
//! per particle-step and error against the exact or reference answer are tabulated and drawn
//! as a Pareto plot per problem (error against wall time, log–log).
//!
//! Errors: Sod and planar Noh, L1(ρ) from the scene's `[exact]` section (Sod: mean over
//! [0.1, 0.9], also L1(P), L1(v); Noh: the reference code's integral norm over [0.05, 0.35]);
//! Sedov 2-D, |R_peak − R_s|/R_s with R_peak the radius of the densest radial bin (bins one
//! lattice spacing wide) and R_s the exact shock radius, plus that bin's mean density
//! (exact 4 for γ = 5/3); McNally KH, |M(1.5) − 0.148|/0.148 (McNally et al. 2012's
//! converged value); water–air tube, |mean water P over x ∈ [−0.10, 0.28] − p*|/p* with the
//! exact p* = 1.33529e7 Pa (validation.md §7.3).
//!
//! Every kernel keeps the support radius at 4 lattice spacings (Wendland C2/C4/C6 with
//! n_per_h 4, the cubic spline, extent 2, with n_per_h 2), so the kernel comparison is at
//! equal neighbour count and the difference is the kernel's shape.
//!
//! Runs are cached: a run directory whose `tradeoff-source.txt` matches the overrides and
//! the FSISPH presets of this build (see [`presets_stamp`]) and that has a `summary.json` is
//! read instead of run again, so an interrupted `compare --tradeoff` continues where it
//! stopped, and a build whose presets changed runs again.

use fsisph_runner::{RunOptions, RunOutcome, read_state_csv};
use serde::Serialize;
use sph_analysis::{Geometry, SedovSolution};
use sph_io::scene::SceneSource;
use sph_io::{PlotOptions, Series, plot_scatter, read_summary};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The two FSISPH presets as this build resolves them, part of every cached run's stamp: a
/// run made before a preset changed (as `fsisph-hllc` did on 2026-12-18, when it took the
/// linear gradient correction) is not mistaken for one of this build.
fn presets_stamp() -> String {
    let json = |c: &fsisph_hydro::FsisphConfig| serde_json::to_string(c).unwrap_or_default();
    format!(
        "fsisph-paper = {}\nfsisph-hllc = {}",
        json(&fsisph_hydro::FsisphConfig::paper()),
        json(&fsisph_hydro::FsisphConfig::hllc())
    )
}

/// How a problem's error is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Metric {
    /// The runner's L1 norms against `[exact]`; the first key is the headline error.
    L1(&'static [&'static str]),
    /// Sedov 2-D: shock-radius error of the densest radial bin and its density.
    SedovShock,
    /// McNally KH: relative error of M at the end time against 0.148.
    KhMode,
    /// Water–air tube: relative error of the mean water pressure on the star plateau.
    StarPressure,
}

/// One problem's ladder.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Name (the output directory and the plot).
    pub name: &'static str,
    /// Scene, relative to `scenes/`.
    pub scene: &'static str,
    /// The error.
    pub metric: Metric,
    /// What the headline error is called in the table.
    pub error_name: &'static str,
    /// `(resolution label, particles-ish count for --max-particles, overrides)`.
    pub rungs: Vec<(String, usize, Vec<String>)>,
    /// Kernels to run (label, overrides); the first is the default.
    pub kernels: Vec<(&'static str, Vec<String>)>,
    /// The kernels other than the default run on this many of the smallest rungs (the
    /// comparison is of the kernel's shape; the largest rungs' cost goes to the default).
    pub kernel_rungs: usize,
    /// Target errors for the recommendation table (the cheapest run reaching each).
    pub targets: &'static [f64],
}

/// The kernels compared on Sod and KH (equal support radius: 4 lattice spacings).
fn kernel_set() -> Vec<(&'static str, Vec<String>)> {
    let k = |t: &str, n: f64| {
        vec![
            format!("kernel.type=\"{t}\""),
            format!("kernel.n_per_h={n:?}"),
        ]
    };
    vec![
        ("wendland-c4", k("wendland-c4", 4.0)),
        ("wendland-c2", k("wendland-c2", 4.0)),
        ("wendland-c6", k("wendland-c6", 4.0)),
        ("cubic-spline", k("cubic-spline", 2.0)),
    ]
}

/// The problems and ladders of issue 7 (validation.md §11).
pub fn problems() -> Vec<Problem> {
    let default_kernel = || vec![("wendland-c4", Vec::new())];
    vec![
        Problem {
            name: "sod",
            scene: "sod.toml",
            metric: Metric::L1(&["l1_rho", "l1_p", "l1_v"]),
            error_name: "L1(ρ)",
            rungs: [100usize, 200, 400, 800]
                .iter()
                .map(|&n| {
                    (
                        format!("N_L={n}"),
                        n + n / 8,
                        vec![format!("regions.0.n=[{n}]")],
                    )
                })
                .collect(),
            kernels: kernel_set(),
            kernel_rungs: 3,
            targets: &[0.01, 0.005],
        },
        Problem {
            name: "noh-planar",
            scene: "noh-planar.toml",
            metric: Metric::L1(&["l1_rho", "l1_v"]),
            error_name: "L1(ρ)",
            rungs: [100usize, 200, 400]
                .iter()
                .map(|&n| (format!("N={n}"), n, vec![format!("regions.0.n=[{n}]")]))
                .collect(),
            kernels: default_kernel(),
            kernel_rungs: 0,
            targets: &[0.02, 0.01],
        },
        Problem {
            name: "sedov-2d",
            scene: "sedov-2d.toml",
            metric: Metric::SedovShock,
            error_name: "|R_peak − R_s|/R_s",
            rungs: [64usize, 128]
                .iter()
                .map(|&n| {
                    (
                        format!("{n}^2"),
                        n * n,
                        vec![format!("regions.0.n=[{n}, {n}]")],
                    )
                })
                .collect(),
            kernels: default_kernel(),
            kernel_rungs: 0,
            targets: &[0.05, 0.02],
        },
        Problem {
            name: "kh-mcnally",
            scene: "kh-mcnally.toml",
            metric: Metric::KhMode,
            error_name: "|M(1.5) − 0.148|/0.148",
            rungs: [64usize, 128, 256]
                .iter()
                .map(|&n| (format!("{n}^2"), n * n, vec![format!("setup.n={n}")]))
                .collect(),
            kernels: kernel_set(),
            kernel_rungs: 1,
            targets: &[0.5, 0.3, 0.25, 0.15, 0.1],
        },
        Problem {
            name: "water-air-tube",
            scene: "water-air-tube.toml",
            metric: Metric::StarPressure,
            error_name: "|p̄ − p*|/p*",
            rungs: [(250usize, 15usize), (500, 30), (1000, 60)]
                .iter()
                .map(|&(w, a)| {
                    (
                        format!("{w}+{a}"),
                        w + a,
                        vec![format!("regions.0.n=[{w}]"), format!("regions.1.n=[{a}]")],
                    )
                })
                .collect(),
            kernels: default_kernel(),
            kernel_rungs: 0,
            targets: &[0.1, 0.03],
        },
    ]
}

/// One measured run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Problem.
    pub problem: String,
    /// Formulation.
    pub formulation: String,
    /// Kernel label.
    pub kernel: String,
    /// Resolution label.
    pub resolution: String,
    /// Particles.
    pub particles: u64,
    /// Steps.
    pub steps: u64,
    /// Wall seconds of the stepping loop.
    pub wall_seconds: f64,
    /// Threads.
    pub threads: u64,
    /// wall × threads × 1e6 / (particles × steps).
    pub core_us_per_particle_step: f64,
    /// The headline error.
    pub error: f64,
    /// Further metrics.
    pub metrics: BTreeMap<String, f64>,
    /// `None` if it ran; else why not (the run failed, or the error could not be measured).
    pub failure: Option<String>,
    /// The formulation rejected the scene up front (PSPH and a non-ideal EOS): not a failure.
    pub not_applicable: bool,
}

/// Sedov: `(|R_peak − R_s|/R_s, peak bin density)` from a 2-D final state.
fn sedov_metric(final_csv: &Path, n_side: usize, t: f64) -> Result<(f64, f64), String> {
    let s = read_state_csv(final_csv).map_err(|e| e.to_string())?;
    let rho = s.fields.get("rho").ok_or("no rho column")?;
    let dr = 1.0 / n_side as f64;
    let nbins = (0.5 / dr) as usize;
    let mut sum = vec![0.0; nbins];
    let mut count = vec![0usize; nbins];
    for (p, r) in s.pos.iter().zip(rho) {
        let radius = p.iter().map(|x| x * x).sum::<f64>().sqrt();
        let b = (radius / dr) as usize;
        if b < nbins {
            sum[b] += r;
            count[b] += 1;
        }
    }
    let (mut best, mut best_rho) = (0usize, f64::NEG_INFINITY);
    for b in 0..nbins {
        if count[b] > 0 && sum[b] / count[b] as f64 > best_rho {
            best_rho = sum[b] / count[b] as f64;
            best = b;
        }
    }
    let r_peak = (best as f64 + 0.5) * dr;
    let exact = SedovSolution::new(Geometry::Cylindrical, 5.0 / 3.0, 1.0, 1.0)
        .and_then(|s| s.shock_radius(t))
        .map_err(|e| e.to_string())?;
    Ok(((r_peak - exact).abs() / exact, best_rho))
}

/// KH: the last `mode_amplitude` of diagnostics.csv.
fn kh_metric(dir: &Path) -> Result<f64, String> {
    let path = dir.join("diagnostics.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or("empty diagnostics.csv")?
        .split(',')
        .collect();
    let col = header
        .iter()
        .position(|h| *h == "mode_amplitude")
        .ok_or("no mode_amplitude column")?;
    let last = lines.last().ok_or("no rows")?;
    last.split(',')
        .nth(col)
        .and_then(|v| v.parse::<f64>().ok())
        .ok_or_else(|| "unreadable mode_amplitude".to_string())
}

/// Water–air: relative error of the mean water (material 0) pressure on [−0.10, 0.28].
fn star_metric(final_csv: &Path) -> Result<f64, String> {
    let p_star = 1.33529e7;
    let s = read_state_csv(final_csv).map_err(|e| e.to_string())?;
    let (mat, p) = (
        s.fields.get("material").ok_or("no material column")?,
        s.fields.get("P").ok_or("no P column")?,
    );
    let vals: Vec<f64> = (0..p.len())
        .filter(|&i| mat[i] == 0.0 && s.pos[i][0] >= -0.10 && s.pos[i][0] <= 0.28)
        .map(|i| p[i])
        .collect();
    if vals.is_empty() {
        return Err("no water particle on the plateau".into());
    }
    let mean = vals.iter().sum::<f64>() / vals.len() as f64;
    Ok((mean - p_star).abs() / p_star)
}

/// Run (or read from the cache) one rung and measure it.
#[allow(clippy::too_many_arguments)]
fn run_rung(
    problem: &Problem,
    scene_dir: &Path,
    formulation: &str,
    kernel: &(&'static str, Vec<String>),
    rung: &(String, usize, Vec<String>),
    out: &Path,
    threads: usize,
) -> Row {
    let dir: PathBuf = out
        .join(problem.name)
        .join(kernel.0)
        .join(rung.0.replace(['^', '='], "").replace('+', "_"))
        .join(formulation);
    let mut sets: Vec<String> = rung.2.clone();
    sets.extend(kernel.1.iter().cloned());
    sets.push(format!("scene.formulation=\"{formulation}\""));
    let mut row = Row {
        problem: problem.name.into(),
        formulation: formulation.into(),
        kernel: kernel.0.into(),
        resolution: rung.0.clone(),
        particles: 0,
        steps: 0,
        wall_seconds: 0.0,
        threads: threads as u64,
        core_us_per_particle_step: 0.0,
        error: f64::NAN,
        metrics: BTreeMap::new(),
        failure: None,
        not_applicable: false,
    };
    let stamp = dir.join("tradeoff-source.txt");
    let key = format!("{}\n{}", sets.join("\n"), presets_stamp());
    let cached = std::fs::read_to_string(&stamp).ok().as_deref() == Some(key.as_str())
        && dir.join("summary.json").is_file();
    if !cached {
        let source = match SceneSource::read(scene_dir.join(problem.scene), sets.clone()) {
            Ok(s) => s,
            Err(e) => {
                row.failure = Some(e.to_string());
                return row;
            }
        };
        let _ = std::fs::remove_dir_all(&dir);
        let opts = RunOptions {
            out_dir: Some(dir.clone()),
            threads: Some(threads),
            ..Default::default()
        };
        match fsisph_runner::run(&source, opts) {
            Ok(RunOutcome::Finished(_)) => {
                let _ = std::fs::write(&stamp, &key);
            }
            Ok(o) => {
                row.failure = Some(format!("did not finish: {o:?}"));
                return row;
            }
            Err(e) => {
                // A rejection before the first step (the runner's Setup error) means the
                // formulation does not apply; a Simulation error is a failed run.
                row.not_applicable = matches!(e, fsisph_runner::RunError::Setup { .. });
                row.failure = Some(e.to_string());
                return row;
            }
        }
    }
    let summary = match read_summary(dir.join("summary.json")) {
        Ok(s) => s,
        Err(e) => {
            row.failure = Some(e.to_string());
            return row;
        }
    };
    row.particles = summary.particles;
    row.steps = summary.steps;
    row.wall_seconds = summary.wall_seconds;
    row.threads = summary.threads;
    row.core_us_per_particle_step = summary.wall_seconds * summary.threads as f64 * 1e6
        / (summary.particles as f64 * summary.steps.max(1) as f64);
    let measured: Result<f64, String> = match problem.metric {
        Metric::L1(keys) => {
            for k in keys {
                if let Some(v) = summary.extra.get(*k) {
                    row.metrics.insert((*k).to_string(), *v);
                }
            }
            summary
                .extra
                .get(keys[0])
                .copied()
                .ok_or_else(|| format!("summary.json has no {}", keys[0]))
        }
        Metric::SedovShock => {
            let n = (summary.particles as f64).sqrt().round() as usize;
            sedov_metric(&dir.join("final.csv"), n, summary.end_time).map(|(e, peak)| {
                row.metrics.insert("peak_rho".into(), peak);
                e
            })
        }
        Metric::KhMode => kh_metric(&dir).map(|m| {
            row.metrics.insert("M".into(), m);
            (m - 0.148).abs() / 0.148
        }),
        Metric::StarPressure => star_metric(&dir.join("final.csv")),
    };
    match measured {
        Ok(e) => row.error = e,
        Err(m) => row.failure = Some(m),
    }
    row
}

/// What to run.
#[derive(Debug, Clone)]
pub struct TradeoffOptions {
    /// Formulations.
    pub formulations: Vec<String>,
    /// Threads per run.
    pub threads: usize,
    /// Skip rungs above this many particles (0: none).
    pub max_particles: usize,
    /// Only the smallest rung of each problem, default kernel only (a smoke run).
    pub quick: bool,
}

/// Run every problem's ladder into `out/<problem>/<kernel>/<resolution>/<formulation>` one
/// run after another (each on `threads` threads); `log` is called after each run. Returns the
/// rows and the rungs skipped for `max_particles`.
pub fn run_tradeoff(
    problems: &[Problem],
    scene_dir: &Path,
    out: &Path,
    opts: &TradeoffOptions,
    log: &dyn Fn(&Row),
) -> (Vec<Row>, Vec<String>) {
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    for p in problems {
        let kernels: Vec<_> = if opts.quick {
            p.kernels.iter().take(1).cloned().collect()
        } else {
            p.kernels.clone()
        };
        let rungs: Vec<_> = if opts.quick {
            p.rungs.iter().take(1).cloned().collect()
        } else {
            p.rungs.clone()
        };
        for (ki, k) in kernels.iter().enumerate() {
            for (ri, rung) in rungs.iter().enumerate() {
                if ki > 0 && ri >= p.kernel_rungs {
                    continue;
                }
                if opts.max_particles > 0 && rung.1 > opts.max_particles {
                    skipped.push(format!("{} {} {}", p.name, k.0, rung.0));
                    continue;
                }
                for f in &opts.formulations {
                    let r = run_rung(p, scene_dir, f, k, rung, out, opts.threads);
                    log(&r);
                    rows.push(r);
                }
            }
        }
    }
    skipped.dedup();
    (rows, skipped)
}

/// The Pareto plot of one problem: error against wall time, log–log, one series per
/// formulation and kernel (points in resolution order).
pub fn pareto_plot(rows: &[Row], problem: &Problem, path: &Path) -> Result<(), sph_io::IoError> {
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in rows.iter().filter(|r| r.problem == problem.name) {
        let k = (r.formulation.clone(), r.kernel.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let pts: Vec<(String, Vec<(f64, f64)>)> = keys
        .iter()
        .map(|(f, k)| {
            let p: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| {
                    r.problem == problem.name
                        && &r.formulation == f
                        && &r.kernel == k
                        && r.failure.is_none()
                        && r.error > 0.0
                        && r.wall_seconds > 0.0
                })
                .map(|r| (r.wall_seconds, r.error))
                .collect();
            (format!("{} {k}", crate::formulation_label(f)), p)
        })
        .filter(|(_, p)| !p.is_empty())
        .collect();
    let series: Vec<Series<'_>> = pts
        .iter()
        .map(|(l, p)| Series {
            label: l,
            points: p,
        })
        .collect();
    // Log axes label only their decades: span whole decades so both axes carry numbers.
    let decades = |vals: &mut dyn Iterator<Item = f64>| -> Option<(f64, f64)> {
        let (lo, hi) = vals
            .filter(|v| *v > 0.0)
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        (lo.is_finite() && hi > 0.0).then(|| {
            let (a, b) = (lo.log10().floor(), hi.log10().ceil());
            (10f64.powf(a), 10f64.powf(if b > a { b } else { a + 1.0 }))
        })
    };
    let x_range = decades(&mut pts.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)));
    let y_range = decades(&mut pts.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)));
    let opts = PlotOptions {
        width: 900,
        height: 620,
        x_range,
        y_range,
        title: format!("{}: error against wall time (2 threads)", problem.name),
        x_label: "wall time per run (s)".into(),
        y_label: problem.error_name.into(),
        log_x: true,
        log_y: true,
    };
    plot_scatter(path, &series, &opts)
}

/// For each problem and target error, the cheapest measured run (least wall time) whose
/// error is at most the target, as markdown table rows
/// `| problem | error ≤ target | formulation, kernel, resolution | wall s |`.
pub fn recommendations(rows: &[Row], problems: &[Problem]) -> String {
    let mut s = String::from(
        "| problem | target | cheapest run reaching it | wall s (threads) | its error |\n|---|---|---|---:|---:|\n",
    );
    for p in problems {
        for &t in p.targets {
            let best = rows
                .iter()
                .filter(|r| r.problem == p.name && r.failure.is_none() && r.error <= t)
                .min_by(|a, b| a.wall_seconds.total_cmp(&b.wall_seconds));
            let cell = match best {
                Some(r) => format!(
                    "{} {}, {} | {:.2} ({}) | {:.3e}",
                    crate::formulation_label(&r.formulation),
                    r.kernel,
                    r.resolution,
                    r.wall_seconds,
                    r.threads,
                    r.error
                ),
                None => "none of the measured runs | — | —".into(),
            };
            // A `|` inside a cell would end it: the error names use |…| for absolute values.
            let name = p.error_name.replace('|', "\\|");
            s.push_str(&format!("| {} | {name} ≤ {t} | {cell} |\n", p.name));
        }
    }
    s
}

/// The markdown table.
pub fn markdown(rows: &[Row], skipped: &[String], command: &str) -> String {
    let mut s = String::from("# Speed against accuracy\n\n");
    s.push_str(&format!(
        "Written by `{command}` (apps/compare/src/tradeoff.rs defines the ladders and the \
         error of each problem). Wall time of the stepping loop on the threads given; \
         core-µs per particle-step = wall × threads × 1e6 / (particles × steps).\n\n"
    ));
    s.push_str(
        "| problem | kernel | resolution | formulation | particles | steps | wall s | threads | core-µs / particle-step | error | other metrics |\n\
         |---|---|---|---|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for r in rows {
        let other = match &r.failure {
            Some(f) if r.not_applicable => format!("n/a: {f}"),
            Some(f) => format!("not measured: {f}"),
            None => r
                .metrics
                .iter()
                .map(|(k, v)| format!("{k} {v:.4}"))
                .collect::<Vec<_>>()
                .join(", "),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {:.2} | {} | {:.2} | {:.4e} | {} |\n",
            r.problem,
            r.kernel,
            r.resolution,
            crate::formulation_label(&r.formulation),
            r.particles,
            r.steps,
            r.wall_seconds,
            r.threads,
            r.core_us_per_particle_step,
            r.error,
            other
        ));
    }
    if !skipped.is_empty() {
        s.push_str("\nSkipped (above --max-particles): ");
        s.push_str(&skipped.join("; "));
        s.push('\n');
    }
    s
}

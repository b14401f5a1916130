//! Stability at the extremes (issue 7): the cases of `scenes/extremes/` (and the water–air
//! tube) run for SPH, PSPH and FSISPH, each judged by the same contract:
//!
//! * it **survives**: reaches its end time with every field finite, ρ > 0 and u ≥ 0 (the
//!   integrator checks this after every step; u may undershoot by 1e-3 of the largest
//!   specific energy, the truncation level of cold gas, `[integrator]
//!   negative_energy_tolerance`), total mass unchanged bit for bit (the masses
//!   of the final state, summed in id order, equal the initial snapshot's), and total energy
//!   conserved to |ΔE/E| < 1e-12 (compatible energy, no external work); in the one case with
//!   open boundaries every final particle's mass is bitwise one of the initial masses (the
//!   inflow creates particles of the lattice mass) and the energy, no longer a closed total,
//!   is reported only;
//! * or it **stops** with a diagnostic (`error.txt`) and a checkpoint of the last good state,
//!   both present on disk;
//! * or the formulation **rejects** the scene up front with an error naming why (PSPH and a
//!   non-ideal EOS);
//! * anything else (a run that finished with lost mass or energy, a stop without its files)
//!   is a **failure** of the contract.
//!
//! Where an exact answer exists the error against it is reported: L1 norms from the scene's
//! `[exact]` section, and for the at-rest contacts the largest speed over the largest sound
//! speed and the largest |P − P0|/P0. `compare --extremes` runs them all and writes
//! `extremes.md` and `extremes.json` (docs/results/extremes.md is that file).

use fsisph_runner::{
    RunError, RunOptions, RunOutcome, StateColumns, read_state_csv, read_state_vtu,
};
use serde::Serialize;
use sph_io::scene::SceneSource;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// One extreme case: a scene and how to judge it.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    /// Short name (the output directory).
    pub name: &'static str,
    /// What it tests, one line.
    pub what: &'static str,
    /// The scene, relative to `scenes/`.
    pub scene: &'static str,
    /// Overrides of every run of the case (a variant of a shared scene).
    pub set: &'static [&'static str],
    /// Overrides of the CI-sized variant (fewer particles, shorter end time).
    pub quick: &'static [&'static str],
    /// The uniform pressure of an at-rest case (the exact answer is "nothing moves").
    pub at_rest_pressure: Option<f64>,
    /// A uniform stream `(ρ, v_x, P, [x_lo, x_hi])` that must stay uniform inside the window.
    pub stream: Option<(f64, f64, f64, [f64; 2])>,
    /// Open boundaries: particles enter and leave, so the energy is not a closed total (not
    /// checked) and mass is checked per particle (every final mass is bitwise an initial one).
    pub open: bool,
}

/// The CI-sized variant of the scales case (and of its variant).
const SCALES_QUICK: &[&str] = &[
    "regions.0.n=[50]",
    "regions.1.n=[50]",
    "scene.end_time=1e-5",
];

/// The cases, in the order of the issue.
pub const CASES: &[Case] = &[
    Case {
        name: "contact-1000",
        what: "water|air contact at rest, density ratio 1000:1",
        scene: "extremes/contact-1000.toml",
        set: &[],
        quick: &[
            "regions.0.n=[50]",
            "regions.1.n=[100]",
            "scene.end_time=5e-4",
        ],
        at_rest_pressure: Some(1e5),
        stream: None,
        open: false,
    },
    Case {
        name: "contact-10000",
        what: "granite (Tillotson)|gas contact at rest, density ratio 10^4:1",
        scene: "extremes/contact-10000.toml",
        set: &[],
        quick: &[
            "regions.0.n=[50]",
            "regions.1.n=[100]",
            "scene.end_time=3e-4",
        ],
        at_rest_pressure: Some(1e5),
        stream: None,
        open: false,
    },
    Case {
        name: "mach-100",
        what: "Mach 100 planar collision onto a wall (cold Noh)",
        scene: "extremes/mach-100.toml",
        set: &[],
        quick: &["regions.0.n=[50]", "scene.end_time=0.3"],
        at_rest_pressure: None,
        stream: None,
        open: false,
    },
    Case {
        name: "mach-1000",
        what: "Mach 1000 planar collision onto a wall (cold Noh)",
        scene: "extremes/mach-1000.toml",
        set: &[],
        quick: &["regions.0.n=[50]", "scene.end_time=0.3"],
        at_rest_pressure: None,
        stream: None,
        open: false,
    },
    Case {
        name: "vacuum-123",
        what: "near-vacuum rarefaction, streams at -2|+2 (Toro 123)",
        scene: "extremes/vacuum-123.toml",
        set: &[],
        quick: &["regions.0.n=[60]", "regions.1.n=[60]"],
        at_rest_pressure: None,
        stream: None,
        open: false,
    },
    Case {
        name: "vacuum-3",
        what: "near-vacuum rarefaction, streams at -3|+3",
        scene: "extremes/vacuum-3.toml",
        set: &[],
        quick: &["regions.0.n=[60]", "regions.1.n=[60]"],
        at_rest_pressure: None,
        stream: None,
        open: false,
    },
    Case {
        name: "gas-on-basalt",
        what: "gas at 10 km/s onto Tillotson basalt",
        scene: "extremes/gas-on-basalt.toml",
        set: &[],
        quick: &[
            "regions.0.n=[50]",
            "regions.1.n=[100]",
            "scene.end_time=4e-6",
        ],
        at_rest_pressure: None,
        stream: None,
        open: false,
    },
    Case {
        name: "water-air-1e4",
        what: "stiffened-gas water at 1e9 Pa against air at 1e5 Pa (pressure ratio 10^4)",
        scene: "water-air-tube.toml",
        set: &[],
        quick: &[
            "regions.0.n=[250]",
            "regions.1.n=[15]",
            "scene.end_time=6e-5",
        ],
        at_rest_pressure: None,
        stream: None,
        open: false,
    },
    Case {
        name: "scales",
        what: "granite at 1e10 Pa beside gas at 1 Pa (density ratio 3e6)",
        scene: "extremes/scales.toml",
        set: &[],
        quick: SCALES_QUICK,
        at_rest_pressure: None,
        stream: None,
        open: false,
    },
    Case {
        name: "scales-averaged",
        what: "the scales case with FSISPH's interface stress averaged across the interface \
               (paper eq. 16–17) instead of each side's own (the fsisph-hllc default)",
        scene: "extremes/scales.toml",
        set: &["fsisph.options={interface_stress=\"averaged\"}"],
        quick: SCALES_QUICK,
        at_rest_pressure: None,
        stream: None,
        open: false,
    },
    Case {
        name: "open-stream",
        what: "uniform subsonic stream through inflow and outflow planes for 10^4 steps",
        scene: "extremes/open-stream.toml",
        set: &[],
        quick: &["scene.end_time=5.0"],
        at_rest_pressure: None,
        stream: Some((1.0, 1.0, 1.0, [0.0, 1.0])),
        open: true,
    },
];

/// How a case ended for one formulation.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "verdict")]
pub enum Verdict {
    /// Reached the end time and met every check.
    Survived,
    /// Reached the end time and met every check, but u went negative at some step (within
    /// the integrator's tolerance, 1e-3 of the largest specific energy), in the final state
    /// or transiently: flagged, not hidden.
    SurvivedNegativeEnergy {
        /// The smallest u over the run (every step; the final state's if the run's minimum
        /// was not recorded).
        min_u: f64,
        /// The step after which it occurred, if recorded.
        step: Option<u64>,
        /// The smallest final u.
        final_min_u: f64,
    },
    /// Stopped with a diagnostic and a checkpoint (both on disk).
    Stopped {
        /// Simulation time of the saved state.
        time: f64,
        /// The diagnostic.
        message: String,
    },
    /// The formulation does not apply (rejected up front, with the reason).
    Rejected {
        /// The error.
        message: String,
    },
    /// The contract was broken (named).
    Failed {
        /// What was broken.
        message: String,
    },
}

impl Verdict {
    /// One word for tables.
    pub fn word(&self) -> &'static str {
        match self {
            Verdict::Survived => "survived",
            Verdict::SurvivedNegativeEnergy { .. } => "survived, u < 0",
            Verdict::Stopped { .. } => "stopped",
            Verdict::Rejected { .. } => "n/a",
            Verdict::Failed { .. } => "FAILED",
        }
    }
}

/// The measured outcome of one case and formulation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseResult {
    /// Case name.
    pub case: String,
    /// Formulation.
    pub formulation: String,
    /// The verdict.
    #[serde(flatten)]
    pub verdict: Verdict,
    /// Particles.
    pub particles: Option<u64>,
    /// Steps taken.
    pub steps: Option<u64>,
    /// Wall seconds.
    pub wall_seconds: Option<f64>,
    /// (E_end − E_0)/|E_0|.
    pub energy_error_relative: Option<f64>,
    /// Final total mass − initial total mass (both summed in id order): 0 means exact. Open
    /// boundaries: the largest distance of a final particle's mass from the initial masses.
    pub mass_change: Option<f64>,
    /// Smallest final density.
    pub min_rho: Option<f64>,
    /// Smallest final specific internal energy.
    pub min_u: Option<f64>,
    /// Smallest density of any particle after any step (`summary.json` `min_rho_over_run`).
    pub min_rho_run: Option<f64>,
    /// Smallest specific energy after any step (`min_u_over_run`), and the step (`min_u_step`).
    pub min_u_run: Option<f64>,
    /// See `min_u_run`.
    pub min_u_step: Option<u64>,
    /// Largest final pressure.
    pub max_p: Option<f64>,
    /// Errors against the exact answer (`l1_rho`, ..., `max_v_over_cs`, `max_dp_over_p0`;
    /// for a stream `max_drho`, `max_dv`, `max_dp`, relative).
    pub errors: BTreeMap<String, f64>,
    /// Open boundaries: particles that entered (alive at the end) and that left.
    pub entered: Option<u64>,
    /// See `entered`.
    pub left: Option<u64>,
}

/// Total mass of a state summed in particle-id order (so that the same set of particles in
/// another memory order gives the same bits).
fn mass_by_id(s: &StateColumns) -> Option<f64> {
    let ids = s.fields.get("id")?;
    let m = s.fields.get("mass")?;
    let mut pairs: Vec<(f64, f64)> = ids.iter().copied().zip(m.iter().copied()).collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    Some(pairs.iter().map(|p| p.1).sum())
}

fn min_of(v: Option<&Vec<f64>>) -> Option<f64> {
    v.map(|v| v.iter().copied().fold(f64::INFINITY, f64::min))
}

fn max_of(v: Option<&Vec<f64>>) -> Option<f64> {
    v.map(|v| v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

/// The scene source of a case (quick: with its CI-sized overrides) for one formulation.
pub fn case_source(
    case: &Case,
    scene_dir: &Path,
    formulation: &str,
    quick: bool,
) -> Result<SceneSource, sph_io::scene::SceneError> {
    let mut sets: Vec<String> = case.set.iter().map(|s| s.to_string()).collect();
    if quick {
        sets.extend(case.quick.iter().map(|s| s.to_string()));
    }
    sets.push(format!("scene.formulation=\"{formulation}\""));
    SceneSource::read(scene_dir.join(case.scene), sets)
}

/// Run one case with one formulation into `out` on `threads` threads and judge it.
pub fn run_case(
    case: &Case,
    scene_dir: &Path,
    formulation: &str,
    quick: bool,
    out: &Path,
    threads: usize,
) -> CaseResult {
    let mut r = CaseResult {
        case: case.name.to_string(),
        formulation: formulation.to_string(),
        verdict: Verdict::Survived,
        particles: None,
        steps: None,
        wall_seconds: None,
        energy_error_relative: None,
        mass_change: None,
        min_rho: None,
        min_u: None,
        min_rho_run: None,
        min_u_run: None,
        min_u_step: None,
        max_p: None,
        errors: BTreeMap::new(),
        entered: None,
        left: None,
    };
    let source = match case_source(case, scene_dir, formulation, quick) {
        Ok(s) => s,
        Err(e) => {
            r.verdict = Verdict::Failed {
                message: format!("scene: {e}"),
            };
            return r;
        }
    };
    let _ = std::fs::remove_dir_all(out);
    let opts = RunOptions {
        out_dir: Some(out.to_path_buf()),
        threads: Some(threads),
        ..Default::default()
    };
    match fsisph_runner::run(&source, opts) {
        Ok(RunOutcome::Finished(rep)) => {
            r.particles = Some(rep.summary.particles);
            r.steps = Some(rep.summary.steps);
            r.wall_seconds = Some(rep.summary.wall_seconds);
            r.energy_error_relative = Some(rep.summary.energy_error_relative);
            let extra = &rep.summary.extra;
            r.min_rho_run = extra.get("min_rho_over_run").copied();
            r.min_u_run = extra.get("min_u_over_run").copied();
            r.min_u_step = extra.get("min_u_step").map(|&s| s as u64);
            r.errors.extend(rep.l1.clone());
            r.verdict = judge_finished(case, out, &rep.final_csv, &mut r);
        }
        Ok(other) => {
            r.verdict = Verdict::Failed {
                message: format!("the run did not finish: {other:?}"),
            };
        }
        Err(RunError::Simulation {
            message,
            time,
            checkpoint,
            diagnostic,
        }) => {
            r.verdict = if checkpoint.is_file() && diagnostic.is_file() {
                Verdict::Stopped { time, message }
            } else {
                Verdict::Failed {
                    message: format!(
                        "stopped at t = {time} ({message}) but without its checkpoint or diagnostic file"
                    ),
                }
            };
        }
        Err(e) => {
            r.verdict = Verdict::Rejected {
                message: e.to_string(),
            };
        }
    }
    r
}

/// The checks of a finished run (see the module doc).
fn judge_finished(case: &Case, out: &Path, final_csv: &Path, r: &mut CaseResult) -> Verdict {
    let fin = match read_state_csv(final_csv) {
        Ok(s) => s,
        Err(e) => {
            return Verdict::Failed {
                message: e.to_string(),
            };
        }
    };
    let first = match read_state_vtu(&out.join("snapshots/snapshot_00000.vtu")) {
        Ok(s) => s,
        Err(e) => {
            return Verdict::Failed {
                message: format!("initial snapshot: {e}"),
            };
        }
    };
    r.min_rho = min_of(fin.fields.get("rho"));
    r.min_u = min_of(fin.fields.get("u"));
    r.max_p = max_of(fin.fields.get("P"));
    if case.open {
        // Particles come and go (over a long run none of the initial ones is left), so the
        // check is per particle: every final mass must be bitwise one of the initial masses
        // (the inflow creates particles of the lattice mass ρ·spacing^D); `mass_change` is
        // the largest distance of a final mass from that set.
        let ids = |s: &StateColumns| -> Vec<u64> {
            s.fields
                .get("id")
                .map_or(Vec::new(), |i| i.iter().map(|&i| i as u64).collect())
        };
        let (a, b) = (ids(&first), ids(&fin));
        let initial: Vec<f64> = first.fields.get("mass").cloned().unwrap_or_default();
        let worst = fin.fields.get("mass").map(|m| {
            m.iter()
                .map(|m| {
                    initial
                        .iter()
                        .map(|m0| (m - m0).abs())
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max)
        });
        r.mass_change = worst;
        let (sa, sb): (
            std::collections::BTreeSet<u64>,
            std::collections::BTreeSet<u64>,
        ) = (a.iter().copied().collect(), b.iter().copied().collect());
        r.left = Some(sa.difference(&sb).count() as u64);
        r.entered = Some(sb.difference(&sa).count() as u64);
    } else {
        let (m1, m0) = (mass_by_id(&fin), mass_by_id(&first));
        if let (Some(m1), Some(m0)) = (m1, m0) {
            r.mass_change = Some(m1 - m0);
        }
    }
    if let Some((rho0, v0, p0, [lo, hi])) = case.stream {
        let inside: Vec<usize> = (0..fin.pos.len())
            .filter(|&i| fin.pos[i][0] >= lo && fin.pos[i][0] <= hi)
            .collect();
        let worst = |name: &str, reference: f64| {
            fin.fields.get(name).map(|c| {
                inside
                    .iter()
                    .map(|&i| (c[i] / reference - 1.0).abs())
                    .fold(0.0, f64::max)
            })
        };
        for (key, name, reference) in [
            ("max_drho", "rho", rho0),
            ("max_dv", "vx", v0),
            ("max_dp", "P", p0),
        ] {
            if let Some(w) = worst(name, reference) {
                r.errors.insert(key.into(), w);
            }
        }
    }
    if let Some(p0) = case.at_rest_pressure {
        let speed = fin.fields.get("vx").map(|v| {
            (0..v.len())
                .map(|i| {
                    ["vx", "vy", "vz"]
                        .iter()
                        .filter_map(|c| fin.fields.get(*c))
                        .map(|c| c[i] * c[i])
                        .sum::<f64>()
                        .sqrt()
                })
                .fold(0.0, f64::max)
        });
        if let (Some(v), Some(c)) = (speed, max_of(fin.fields.get("cs"))) {
            r.errors.insert("max_v_over_cs".into(), v / c);
        }
        if let Some(p) = fin.fields.get("P") {
            let dp = p.iter().map(|p| (p - p0).abs()).fold(0.0, f64::max) / p0;
            r.errors.insert("max_dp_over_p0".into(), dp);
        }
    }
    let finite = fin.fields.values().all(|c| c.iter().all(|x| x.is_finite()))
        && fin.pos.iter().all(|c| c.iter().all(|x| x.is_finite()));
    if !finite {
        return Verdict::Failed {
            message: "final state has a non-finite value".into(),
        };
    }
    // u ≥ 0 up to the integrator's default tolerance (1e-3 of the largest specific energy:
    // the truncation-level undershoot of cold gas under compatible energy).
    let e_max = match (fin.fields.get("u"), fin.fields.get("vx")) {
        (Some(u), Some(_)) => (0..u.len())
            .map(|i| {
                u[i] + 0.5
                    * ["vx", "vy", "vz"]
                        .iter()
                        .filter_map(|c| fin.fields.get(*c))
                        .map(|c| c[i] * c[i])
                        .sum::<f64>()
            })
            .fold(0.0, f64::max),
        _ => f64::NAN,
    };
    let rho_ok = r.min_rho.is_some_and(|v| v > 0.0) && r.min_rho_run.is_none_or(|v| v > 0.0);
    let u_ok = r.min_u.is_some_and(|v| v >= -1e-3 * e_max);
    if !rho_ok || !u_ok {
        return Verdict::Failed {
            message: format!(
                "final state has min rho {:?}, min u {:?}",
                r.min_rho, r.min_u
            ),
        };
    }
    if r.mass_change != Some(0.0) {
        return Verdict::Failed {
            message: format!("total mass changed by {:?}", r.mass_change),
        };
    }
    // Energy: compatible energy conserves it to round-off; 1e-12 leaves ~1e3 ulps of the
    // per-step summation error over a few thousand steps (measured 1e-15..1e-13).
    let de = r.energy_error_relative.unwrap_or(f64::NAN);
    if !case.open && (de.is_nan() || de.abs() >= 1e-12) {
        return Verdict::Failed {
            message: format!("energy error {de:e} (allowed 1e-12)"),
        };
    }
    // The run's minimum (every step) when recorded: a transient undershoot that recovered
    // is flagged as well as one left in the final state.
    let final_u = r.min_u.unwrap_or(f64::NAN);
    match r.min_u_run.or(r.min_u) {
        Some(u) if u < 0.0 => Verdict::SurvivedNegativeEnergy {
            min_u: u,
            step: r.min_u_run.and(r.min_u_step),
            final_min_u: final_u,
        },
        _ => Verdict::Survived,
    }
}

/// Run `cases` × `formulations` into `out/<case>/<formulation>`, `workers` runs at a time
/// (each on one thread: the 1-D cases are far too small to split). Results in input order.
pub fn run_all(
    cases: &[Case],
    formulations: &[String],
    scene_dir: &Path,
    quick: bool,
    out: &Path,
    workers: usize,
    log: &(dyn Fn(&CaseResult) + Sync),
) -> Vec<CaseResult> {
    let jobs: Vec<(Case, String)> = cases
        .iter()
        .flat_map(|c| formulations.iter().map(move |f| (*c, f.clone())))
        .collect();
    let results: Mutex<Vec<Option<CaseResult>>> = Mutex::new(vec![None; jobs.len()]);
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..workers.max(1) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some((case, f)) = jobs.get(k) else { break };
                    let dir: PathBuf = out.join(case.name).join(f);
                    let r = run_case(case, scene_dir, f, quick, &dir, 1);
                    log(&r);
                    if let Ok(mut v) = results.lock() {
                        v[k] = Some(r);
                    }
                }
            });
        }
    });
    results
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect()
}

fn fmt_opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map_or("—".into(), f)
}

/// The markdown table of the results (one row per case and formulation).
pub fn markdown(results: &[CaseResult], quick: bool, command: &str) -> String {
    let mut s = String::new();
    s.push_str("# Stability at the extremes\n\n");
    s.push_str(&format!(
        "Written by `{command}` ({}; apps/compare/src/extremes.rs states the contract). \
         `survived`: end time reached, all fields finite, ρ > 0, u ≥ 0 after every step \
         (`survived, u < 0`: some u negative at some step, final or transient, but above \
         −1e-3 of the largest specific energy), total mass \
         unchanged bit for bit, |ΔE/E| < 1e-12 (open boundaries: each particle's mass \
         unchanged, energy reported only); `stopped`: a diagnostic and a checkpoint \
         were written; `n/a`: the formulation rejects the scene; `FAILED`: the contract was \
         broken.\n\n",
        if quick {
            "CI-sized variants"
        } else {
            "full cases"
        }
    ));
    let cases: Vec<&str> = {
        let mut v: Vec<&str> = Vec::new();
        for r in results {
            if !v.contains(&r.case.as_str()) {
                v.push(&r.case);
            }
        }
        v
    };
    s.push_str("| case | SPH | PSPH | FSISPH |\n|---|---|---|---|\n");
    for c in &cases {
        let cell = |f: &str| {
            results
                .iter()
                .find(|r| r.case == *c && r.formulation == f)
                .map_or("—".to_string(), |r| r.verdict.word().to_string())
        };
        s.push_str(&format!(
            "| {c} | {} | {} | {} |\n",
            cell("sph"),
            cell("psph"),
            cell("fsisph")
        ));
    }
    s.push_str("\n## Details\n\n");
    s.push_str(
        "| case | formulation | verdict | particles | steps | wall s | \\|ΔE/E\\| | Δmass | min ρ (final / run) | min u (final / run, step) | max P | errors against the exact answer |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let mut errors = r
            .errors
            .iter()
            .map(|(k, v)| format!("{k} {v:.4e}"))
            .collect::<Vec<_>>();
        if let (Some(e), Some(l)) = (r.entered, r.left) {
            errors.push(format!(
                "{e} of the final particles entered through the inflow, {l} initial ones left"
            ));
        }
        let errors = errors.join(", ");
        let rho_col = format!(
            "{} / {}",
            fmt_opt(r.min_rho, |v| format!("{v:.4e}")),
            fmt_opt(r.min_rho_run, |v| format!("{v:.4e}"))
        );
        let u_col = format!(
            "{} / {}{}",
            fmt_opt(r.min_u, |v| format!("{v:.4e}")),
            fmt_opt(r.min_u_run, |v| format!("{v:.4e}")),
            r.min_u_step.map_or(String::new(), |k| format!(" ({k})"))
        );
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.case,
            r.formulation,
            r.verdict.word(),
            r.particles.map_or("—".into(), |v| v.to_string()),
            r.steps.map_or("—".into(), |v| v.to_string()),
            fmt_opt(r.wall_seconds, |v| format!("{v:.2}")),
            fmt_opt(r.energy_error_relative, |v| format!("{:.1e}", v.abs())),
            fmt_opt(r.mass_change, |v| format!("{v:e}")),
            rho_col,
            u_col,
            fmt_opt(r.max_p, |v| format!("{v:.4e}")),
            if errors.is_empty() {
                "—".into()
            } else {
                errors
            },
        ));
    }
    let notes: Vec<String> = results
        .iter()
        .filter_map(|r| match &r.verdict {
            Verdict::Stopped { time, message } => Some(format!(
                "* {} / {}: stopped at t = {time:e}: {message}",
                r.case, r.formulation
            )),
            Verdict::Rejected { message } => Some(format!(
                "* {} / {}: rejected: {message}",
                r.case, r.formulation
            )),
            Verdict::Failed { message } => Some(format!(
                "* {} / {}: FAILED: {message}",
                r.case, r.formulation
            )),
            Verdict::SurvivedNegativeEnergy {
                min_u,
                step,
                final_min_u,
            } => Some(format!(
                "* {} / {}: finished, but u went negative (run minimum u = {min_u:e}{}; \
                 final minimum {final_min_u:e}), within the integrator's tolerance of 1e-3 of \
                 the largest specific energy",
                r.case,
                r.formulation,
                step.map_or(String::new(), |k| format!(" after step {k}"))
            )),
            Verdict::Survived => None,
        })
        .collect();
    if !notes.is_empty() {
        s.push_str("\n## Stops, rejections and failures\n\n");
        for n in notes {
            s.push_str(&n);
            s.push('\n');
        }
    }
    s
}

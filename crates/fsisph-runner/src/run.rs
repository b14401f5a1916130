//! The run loop: initialise, step to the end time with snapshots and checkpoints, and write
//! the results; resume from a checkpoint.

use crate::RunError;
use crate::build::{Sim, build_simulation};
use crate::diagnostics::{ProblemDiagnostics, write_diagnostics_csv};
use crate::exact::{Computed, Exact, curve, l1_errors};
use crate::output::{DomainBox, StateColumns, render_state, write_state_csv, write_vtu_snapshot};
use crate::setup::resolve_setup;
use serde::{Deserialize, Serialize};
use sph_core::{Dim, Dimension, Particles};
use sph_integrators::IntegratorState;
use sph_io::scene::{Format, Scene, SceneSource};
use sph_io::{
    RunSummary, VtuSeries, atomic_write, read_checkpoint, write_checkpoint, write_summary,
};
use sph_kernels::{Kernel, KernelKind};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Where a run stands, passed to the progress callback after every step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time.
    pub time: f64,
    /// End time of the scene.
    pub end_time: f64,
    /// Steps taken (over all sessions of a resumed run).
    pub step: u64,
    /// The last step.
    pub dt: f64,
    /// Number of particles.
    pub particles: usize,
    /// Wall-clock seconds of this session's stepping.
    pub wall_seconds: f64,
}

/// A progress callback.
pub type ProgressFn = Box<dyn FnMut(&Progress) + Send>;

/// How to run.
#[derive(Default)]
pub struct RunOptions {
    /// Output directory (default `out/<scene name>`; for a resume, the checkpoint's directory).
    pub out_dir: Option<PathBuf>,
    /// Worker threads (default: rayon's choice, one per core).
    pub threads: Option<usize>,
    /// Called after every step.
    pub progress: Option<ProgressFn>,
    /// When set (e.g. by Ctrl-C), the run checkpoints and returns [`RunOutcome::Stopped`]
    /// before its next step.
    pub stop: Option<Arc<AtomicBool>>,
}

/// What a finished run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// Output directory.
    pub out_dir: PathBuf,
    /// The summary written to `summary.json`.
    pub summary: RunSummary,
    /// L1 errors against the exact solution (`l1_rho`, `l1_v`, `l1_p`, `l1_u`), if any.
    pub l1: BTreeMap<String, f64>,
    /// `final.csv`.
    pub final_csv: PathBuf,
    /// The PNG of the render field, if written.
    pub png: Option<PathBuf>,
}

/// How a run ended without error.
#[derive(Debug, Clone, PartialEq)]
pub enum RunOutcome {
    /// Reached the end time.
    Finished(RunReport),
    /// The stop flag was set; the state is in `checkpoint`.
    Stopped {
        /// The checkpoint to resume from.
        checkpoint: PathBuf,
        /// Simulated time reached.
        time: f64,
        /// Steps taken.
        steps: u64,
    },
}

/// Run bookkeeping a resume needs besides the simulation state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bookkeeping {
    /// Total energy at t = 0.
    pub e0: f64,
    /// Total momentum at t = 0.
    pub p0: Vec<f64>,
    /// Σ m|v| at t = 0.
    pub m_speed0: f64,
    /// Σ m c at t = 0 (the momentum scale of a gas at rest).
    pub m_sound0: f64,
    /// Index k of the next periodic snapshot (at k · snapshot_every).
    pub next_snapshot: u64,
    /// Wall seconds of earlier sessions.
    pub wall_before: f64,
    /// Index k of the next diagnostics sample (at k · diagnostics_every).
    pub next_diagnostic: u64,
    /// Diagnostics samples so far, each `[t, values...]` (rewritten to diagnostics.csv).
    pub diagnostics: Vec<Vec<f64>>,
    /// Smallest density and specific energy of any real particle after any step so far
    /// (and at t = 0), and the step at which that u occurred: the final state alone hides a
    /// transient undershoot that recovered (`summary.json` keys `min_rho_over_run`,
    /// `min_u_over_run`, `min_u_step`).
    pub run_min: RunMinima,
}

/// Running minima of a run ([`Bookkeeping::run_min`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunMinima {
    /// Smallest ρ seen.
    pub rho: f64,
    /// Smallest u seen.
    pub u: f64,
    /// Step after which the smallest u was seen (0: the initial state).
    pub u_step: u64,
}

impl RunMinima {
    /// The minima of the real particles of `p` (the first `n`) at step `step`.
    fn of<const D: usize>(p: &Particles<D>, n: usize, step: u64) -> Self {
        let min = |v: &[f64]| v[..n].iter().copied().fold(f64::INFINITY, f64::min);
        Self {
            rho: min(p.rho()),
            u: min(p.u()),
            u_step: step,
        }
    }

    /// Fold in the state after step `step`. Ties keep the earlier step.
    fn update<const D: usize>(&mut self, p: &Particles<D>, n: usize, step: u64) {
        let now = Self::of(p, n, step);
        self.rho = self.rho.min(now.rho);
        if now.u < self.u {
            self.u = now.u;
            self.u_step = step;
        }
    }
}

/// Everything a bitwise-identical resume needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunCheckpoint<const D: usize> {
    /// The scene text and overrides the simulation was built from.
    pub source: SceneSource,
    /// Real particles.
    pub particles: Particles<D>,
    /// Integrator state.
    pub state: IntegratorState<D>,
    /// Run bookkeeping.
    pub book: Bookkeeping,
}

/// A checkpoint of any dimension (what `checkpoint.bin` holds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum AnyCheckpoint {
    /// 1-D.
    D1(RunCheckpoint<1>),
    /// 2-D.
    D2(RunCheckpoint<2>),
    /// 3-D.
    D3(RunCheckpoint<3>),
}

impl AnyCheckpoint {
    /// Read `checkpoint.bin`.
    pub fn read(path: &Path) -> Result<Self, RunError> {
        read_checkpoint(path).map_err(|e| {
            // sph-io's errors already name the file; the run error names it once.
            let text = e.to_string();
            let prefix = format!("{}: ", path.display());
            RunError::BadFile {
                path: path.to_path_buf(),
                message: text.strip_prefix(&prefix).unwrap_or(&text).to_string(),
            }
        })
    }

    /// The scene source it carries.
    pub fn source(&self) -> &SceneSource {
        match self {
            AnyCheckpoint::D1(c) => &c.source,
            AnyCheckpoint::D2(c) => &c.source,
            AnyCheckpoint::D3(c) => &c.source,
        }
    }
}

trait Wrap<const D: usize> {
    fn wrap(c: RunCheckpoint<D>) -> AnyCheckpoint;
}
impl Wrap<1> for AnyCheckpoint {
    fn wrap(c: RunCheckpoint<1>) -> AnyCheckpoint {
        AnyCheckpoint::D1(c)
    }
}
impl Wrap<2> for AnyCheckpoint {
    fn wrap(c: RunCheckpoint<2>) -> AnyCheckpoint {
        AnyCheckpoint::D2(c)
    }
}
impl Wrap<3> for AnyCheckpoint {
    fn wrap(c: RunCheckpoint<3>) -> AnyCheckpoint {
        AnyCheckpoint::D3(c)
    }
}

/// Default output directory of a scene: `out/<scene name>`.
pub fn default_out_dir(scene: &Scene) -> PathBuf {
    Path::new("out").join(&scene.scene.name)
}

/// Run a scene from t = 0.
pub fn run(source: &SceneSource, opts: RunOptions) -> Result<RunOutcome, RunError> {
    let scene = source.parse()?;
    let out = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| default_out_dir(&scene));
    in_pool(opts.threads, move || match scene.scene.dim {
        1 => drive::<1>(source, &scene, out, opts, None),
        2 => drive::<2>(source, &scene, out, opts, None),
        _ => drive::<3>(source, &scene, out, opts, None),
    })
}

/// Resume from a checkpoint written by [`run`] (Ctrl-C, periodic or after an error). The
/// simulation is rebuilt from the scene text and overrides stored in the checkpoint, then
/// restored, so the final state is bitwise identical to an uninterrupted run.
pub fn resume(checkpoint: &Path, opts: RunOptions) -> Result<RunOutcome, RunError> {
    let ck = AnyCheckpoint::read(checkpoint)?;
    let source = ck.source().clone();
    let scene = source.parse()?;
    let out = opts.out_dir.clone().unwrap_or_else(|| {
        checkpoint
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    });
    let dim = scene.scene.dim;
    let path = checkpoint.to_path_buf();
    let mismatch = move |d: usize| RunError::BadFile {
        path,
        message: format!("holds a {d}-D state but its scene has `scene.dim` = {dim}"),
    };
    in_pool(opts.threads, move || match (ck, dim) {
        (AnyCheckpoint::D1(c), 1) => drive::<1>(&source, &scene, out, opts, Some(c)),
        (AnyCheckpoint::D2(c), 2) => drive::<2>(&source, &scene, out, opts, Some(c)),
        (AnyCheckpoint::D3(c), 3) => drive::<3>(&source, &scene, out, opts, Some(c)),
        (AnyCheckpoint::D1(_), _) => Err(mismatch(1)),
        (AnyCheckpoint::D2(_), _) => Err(mismatch(2)),
        (AnyCheckpoint::D3(_), _) => Err(mismatch(3)),
    })
}

fn in_pool<R: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> Result<R, RunError> + Send,
) -> Result<R, RunError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| RunError::Threads(e.to_string()))?;
    pool.install(f)
}

/// True once `t` is at `target` up to round-off (a step that lands on its stop time can
/// fall an ulp short; stepping again would take a sliver step).
fn reached(t: f64, target: f64) -> bool {
    t >= target - 1e-12 * target.abs().max(f64::MIN_POSITIVE)
}

fn sim_error<'a>(
    file: &'a str,
    key: &'a str,
) -> impl Fn(sph_integrators::IntegratorError) -> RunError + 'a {
    move |e| RunError::Setup {
        file: file.to_string(),
        key: key.to_string(),
        message: e.to_string(),
    }
}

struct Session<'a, const D: usize> {
    source: &'a SceneSource,
    scene: &'a Scene,
    out: PathBuf,
    sim: Sim<D>,
    book: Bookkeeping,
    started: Instant,
    series: Option<VtuSeries>,
    diag: Option<ProblemDiagnostics>,
    /// How many of this process's steps each time-step criterion limited (a resumed run
    /// counts its last segment only, like the phase times; not checkpointed).
    dt_limits: std::collections::BTreeMap<&'static str, u64>,
}

impl<const D: usize> Session<'_, D>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
    AnyCheckpoint: Wrap<D>,
{
    fn checkpoint_path(&self) -> PathBuf {
        self.out.join("checkpoint.bin")
    }

    fn wall(&self) -> f64 {
        self.book.wall_before + self.started.elapsed().as_secs_f64()
    }

    fn write_checkpoint(&self) -> Result<PathBuf, RunError> {
        let (particles, state) = self.sim.checkpoint();
        let mut book = self.book.clone();
        book.wall_before = self.wall();
        let ck = <AnyCheckpoint as Wrap<D>>::wrap(RunCheckpoint {
            source: self.source.clone(),
            particles,
            state,
            book,
        });
        let path = self.checkpoint_path();
        write_checkpoint(&path, &ck)?;
        Ok(path)
    }

    fn thermo(&self) -> Result<(Vec<f64>, Vec<f64>), RunError> {
        let t = self
            .sim
            .output_thermo()
            .map_err(|e| self.fail(e.to_string()))?;
        Ok((t.pressure, t.sound_speed))
    }

    fn fail(&self, message: String) -> RunError {
        // Lose nothing: the driver restored the last good state; save it and the diagnostic.
        let diagnostic = self.out.join("error.txt");
        let checkpoint = self.checkpoint_path();
        let saved = self.write_checkpoint();
        let _ = atomic_write(&diagnostic, |w| {
            writeln!(w, "{message}")?;
            if let Err(e) = &saved {
                writeln!(w, "writing the checkpoint failed too: {e}")?;
            }
            Ok(())
        });
        RunError::Simulation {
            message,
            time: self.sim.time(),
            checkpoint,
            diagnostic,
        }
    }

    /// Sample the problem's diagnostics now and rewrite diagnostics.csv.
    fn sample_diagnostics(&mut self) -> Result<(), RunError> {
        let Some(d) = &self.diag else {
            return Ok(());
        };
        let p = self.sim.real_particles();
        let (pr, _) = self.thermo()?;
        let values = d
            .sample(&p, &pr)
            .map_err(|m| self.fail(format!("diagnostics: {m}")))?;
        let mut row = vec![self.sim.time()];
        row.extend(values);
        self.book.diagnostics.push(row);
        let path = self.out.join("diagnostics.csv");
        write_diagnostics_csv(&path, d.names(), &self.book.diagnostics)?;
        Ok(())
    }

    /// Write snapshot number `index` (0 at t = 0, k at k · snapshot_every, and the final one
    /// after the last periodic one), so the CSV and VTU names agree and sort by time.
    fn snapshot(&mut self, index: u64) -> Result<(), RunError> {
        let p = self.sim.real_particles();
        let (pr, cs) = self.thermo()?;
        let formats = &self.scene.output.formats;
        if let Some(series) = self.series.as_mut() {
            write_vtu_snapshot(series, self.sim.time(), &p, &pr, &cs)?;
        }
        if formats.contains(&Format::Csv) {
            let path = self
                .out
                .join("snapshots")
                .join(format!("snapshot_{index:05}_t{:.6e}.csv", self.sim.time()));
            write_state_csv(&path, &p, &pr, &cs)?;
        }
        Ok(())
    }
}

fn drive<const D: usize>(
    source: &SceneSource,
    scene: &Scene,
    out: PathBuf,
    mut opts: RunOptions,
    resume_from: Option<RunCheckpoint<D>>,
) -> Result<RunOutcome, RunError>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
    AnyCheckpoint: Wrap<D>,
{
    let file = source.file.as_str();
    let mut sim = build_simulation::<D>(scene, file)?;
    let diag = match resolve_setup(scene, sim.materials(), file)? {
        Some(setup) => ProblemDiagnostics::for_scene(scene, &setup),
        None => None,
    };
    let snap_dir = out.join("snapshots");
    std::fs::create_dir_all(&snap_dir).map_err(|e| RunError::Output {
        path: snap_dir.clone(),
        message: e.to_string(),
    })?;
    // These files say how a session ended: drop an earlier session's, so the directory never
    // shows a stale verdict (a resumed run that now finishes beside an old error.txt, a rerun
    // that now fails beside an old summary.json and final.csv).
    for stale in ["summary.json", "error.txt", "final.csv"] {
        let path = out.join(stale);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(RunError::Output {
                    path,
                    message: e.to_string(),
                });
            }
            _ => {}
        }
    }
    let resumed = resume_from.is_some();
    let book = match resume_from {
        Some(ck) => {
            sim.restore(ck.particles, ck.state)
                .map_err(|e| RunError::BadFile {
                    path: out.join("checkpoint.bin"),
                    message: e.to_string(),
                })?;
            ck.book
        }
        None => {
            sim.initialize().map_err(sim_error(file, "regions"))?;
            let t = sim.output_thermo().map_err(sim_error(file, "regions"))?;
            let p = sim.particles();
            let n = sim.n_real();
            let m_speed: Vec<f64> = (0..n).map(|i| p.mass()[i] * p.vel()[i].norm()).collect();
            let m_sound: Vec<f64> = (0..n).map(|i| p.mass()[i] * t.sound_speed[i]).collect();
            Bookkeeping {
                e0: sim.total_energy(),
                p0: sim.total_momentum().as_slice().to_vec(),
                m_speed0: sph_core::deterministic_sum(&m_speed),
                m_sound0: sph_core::deterministic_sum(&m_sound),
                next_snapshot: 1,
                wall_before: 0.0,
                next_diagnostic: 1,
                diagnostics: Vec::new(),
                run_min: RunMinima::of(p, n, 0),
            }
        }
    };
    let wants_vtu = scene.output.formats.contains(&Format::Vtu);
    let series = match (wants_vtu, resumed) {
        (false, _) => None,
        (true, true) if snap_dir.join("snapshot.pvd").exists() => {
            Some(VtuSeries::resume(&snap_dir, "snapshot", sim.time())?)
        }
        (true, _) => Some(VtuSeries::new(&snap_dir, "snapshot")?),
    };
    let mut s = Session {
        source,
        scene,
        out,
        sim,
        book,
        started: Instant::now(),
        series,
        diag,
        dt_limits: Default::default(),
    };
    if !resumed {
        s.snapshot(0)?;
        s.sample_diagnostics()?;
    }
    let end = scene.scene.end_time;
    let every = scene.output.snapshot_every;
    let snap_time = |k: u64| {
        every
            .map(|e| k as f64 * e)
            .filter(|t| !reached(*t, end))
            .unwrap_or(end)
    };
    // Diagnostics every `diagnostics_every` (default end/60) when the scene has a problem.
    let diag_every = scene.output.diagnostics_every.unwrap_or(end / 60.0);
    let has_diag = s.diag.is_some();
    let diag_time = |k: u64| {
        if !has_diag {
            return f64::INFINITY;
        }
        let t = k as f64 * diag_every;
        if reached(t, end) { end } else { t }
    };
    let mut last_ck_step = s.sim.steps();
    let mut last_ck_wall = Instant::now();
    loop {
        let snap_target = snap_time(s.book.next_snapshot);
        let diag_target = diag_time(s.book.next_diagnostic);
        let target = snap_target.min(diag_target);
        while !reached(s.sim.time(), target) {
            if opts.stop.as_ref().is_some_and(|f| f.load(Ordering::SeqCst)) {
                let checkpoint = s.write_checkpoint()?;
                return Ok(RunOutcome::Stopped {
                    checkpoint,
                    time: s.sim.time(),
                    steps: s.sim.steps(),
                });
            }
            let info = match s.sim.step(target) {
                Ok(info) => info,
                Err(e) => return Err(s.fail(e.to_string())),
            };
            *s.dt_limits.entry(info.vote.reason).or_insert(0) += 1;
            // O(N) per step, against a step's O(N × neighbours) pair loops.
            s.book
                .run_min
                .update(s.sim.particles(), s.sim.n_real(), s.sim.steps());
            if let Some(cb) = opts.progress.as_mut() {
                cb(&Progress {
                    time: s.sim.time(),
                    end_time: end,
                    step: s.sim.steps(),
                    dt: info.dt,
                    particles: s.sim.n_real(),
                    wall_seconds: s.started.elapsed().as_secs_f64(),
                });
            }
            let by_steps = scene
                .output
                .checkpoint_every
                .is_some_and(|n| s.sim.steps() - last_ck_step >= n);
            let by_wall = scene
                .output
                .checkpoint_wall_seconds
                .is_some_and(|w| last_ck_wall.elapsed().as_secs_f64() >= w);
            if by_steps || by_wall {
                s.write_checkpoint()?;
                last_ck_step = s.sim.steps();
                last_ck_wall = Instant::now();
            }
        }
        if reached(target, diag_target) {
            s.sample_diagnostics()?;
            s.book.next_diagnostic += 1;
        }
        if reached(target, end) {
            break;
        }
        if reached(target, snap_target) {
            s.snapshot(s.book.next_snapshot)?;
            s.book.next_snapshot += 1;
        }
    }
    s.snapshot(s.book.next_snapshot)?;
    finish(&mut s)
}

fn finish<const D: usize>(s: &mut Session<'_, D>) -> Result<RunOutcome, RunError>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
    AnyCheckpoint: Wrap<D>,
{
    let wall = s.wall();
    let scene = s.scene;
    let p = s.sim.real_particles();
    let (pr, cs) = s.thermo()?;
    let final_csv = s.out.join("final.csv");
    write_state_csv(&final_csv, &p, &pr, &cs)?;

    let n = p.len();
    let e1 = s.sim.total_energy();
    let p1 = s.sim.total_momentum();
    let dp: f64 = (0..D)
        .map(|a| (p1[a] - s.book.p0[a]).powi(2))
        .sum::<f64>()
        .sqrt();
    let m_speed1: Vec<f64> = (0..n).map(|i| p.mass()[i] * p.vel()[i].norm()).collect();
    // Momentum scale: Σ m|v| (the larger of start and end), or Σ m c for a gas at rest.
    let scale = s.book.m_speed0.max(sph_core::deterministic_sum(&m_speed1));
    let scale = if scale > 0.0 { scale } else { s.book.m_sound0 };
    let momentum_error = if scale > 0.0 { dp / scale } else { dp };
    let energy_error = if s.book.e0 != 0.0 {
        (e1 - s.book.e0) / s.book.e0.abs()
    } else {
        e1 - s.book.e0
    };

    let mut l1 = BTreeMap::new();
    let mut exact_curve = None;
    let field = scene.output.render_field.as_str();
    if let Some(spec) = &scene.exact {
        let exact = Exact::new(spec, D).map_err(|message| RunError::Setup {
            file: s.source.file.clone(),
            key: "exact".into(),
            message,
        })?;
        let mut c = Computed::default();
        for i in 0..n {
            let x = p.pos()[i].as_slice();
            let dir = exact.direction(x);
            c.s.push(exact.coordinate(x));
            c.v.push(p.vel()[i].iter().zip(&dir).map(|(v, d)| v * d).sum());
        }
        c.rho = p.rho().to_vec();
        c.p = pr.clone();
        c.u = p.u().to_vec();
        l1 = l1_errors(&exact, spec, &c, s.sim.time()).map_err(|message| RunError::Setup {
            file: s.source.file.clone(),
            key: "exact".into(),
            message,
        })?;
        if D == 1 {
            let xs = p.pos().iter().map(|x| x[0]);
            let (a, b) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
            exact_curve = curve(&exact, field, a, b, s.sim.time(), 1000);
        }
    }

    let steps = s.sim.steps();
    let mut extra = l1.clone();
    extra.insert("momentum_error_absolute".into(), dp);
    extra.insert("energy_initial".into(), s.book.e0);
    extra.insert("energy_final".into(), e1);
    // Where the time went (wall seconds of each phase, summed over the steps of this process;
    // a resumed run counts only its last segment): the profile a user needs to see which
    // loop dominates a scene.
    let t = s.sim.phase_times();
    for (name, secs) in [
        ("neighbors", t.neighbors),
        ("summation", t.summation),
        ("aux", t.aux),
        ("evaluate", t.evaluate),
        ("compatible", t.compatible),
        ("update", t.update),
    ] {
        extra.insert(format!("phase_{name}_seconds"), secs);
    }
    // Which criterion set the steps (`dt_limit_<criterion>_steps`, e.g. `sound_speed`,
    // `viscous_diffusion`): tells a user why a run takes the steps it takes.
    for (reason, count) in &s.dt_limits {
        extra.insert(
            format!("dt_limit_{}_steps", reason.replace(' ', "_")),
            *count as f64,
        );
    }
    // Step attempts rejected for their state (negative u, non-finite) and retried with half
    // the step (`integrator.step_retries`); counted like the phase times (this process only).
    extra.insert("retried_steps".into(), s.sim.retried_steps() as f64);
    extra.insert("min_rho_over_run".into(), s.book.run_min.rho);
    extra.insert("min_u_over_run".into(), s.book.run_min.u);
    extra.insert("min_u_step".into(), s.book.run_min.u_step as f64);
    let summary = RunSummary {
        steps,
        end_time: s.sim.time(),
        wall_seconds: wall,
        particles: n as u64,
        particle_steps_per_second: if wall > 0.0 {
            n as f64 * steps as f64 / wall
        } else {
            0.0
        },
        energy_error_relative: energy_error,
        momentum_error,
        formulation: scene.scene.formulation.to_string(),
        scene: scene.scene.name.clone(),
        threads: rayon::current_num_threads() as u64,
        dimension: D as u8,
        extra,
    };
    write_summary(s.out.join("summary.json"), &summary)?;

    let png = if scene.output.png {
        let path = s.out.join(format!("final_{field}.png"));
        let state = StateColumns::from_particles(&p, &pr, &cs);
        let title = format!(
            "{} ({}) {field} at t = {:.4e}",
            scene.scene.name,
            scene.scene.formulation,
            s.sim.time()
        );
        render_state(
            &state,
            field,
            scene.kernel.kind,
            &path,
            &title,
            exact_curve.as_deref(),
            DomainBox::of(s.sim.domain()).as_ref(),
        )?;
        Some(path)
    } else {
        None
    };
    Ok(RunOutcome::Finished(RunReport {
        out_dir: s.out.clone(),
        summary,
        l1,
        final_csv,
        png,
    }))
}

/// Render `field` of a CSV state (`final.csv`, a CSV snapshot) or a checkpoint to `out`.
pub fn render_file(
    input: &Path,
    field: &str,
    out: &Path,
    scene: Option<&Path>,
) -> Result<(), RunError> {
    let ext = input
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    // A CSV or VTU state does not know its box or kernel: drawn over the particles' extent
    // with no wrap and the default kernel, unless `scene` names the scene that made it. A
    // checkpoint carries its scene.
    let (state, kernel, title, domain) = if ext == "csv" || ext == "vtu" {
        let state = if ext == "csv" {
            crate::output::read_state_csv(input)?
        } else {
            crate::output::read_state_vtu(input)?
        };
        let (kernel, domain) = match scene {
            Some(path) => {
                let sc = Scene::load(path, Vec::new())?;
                let file = path.display().to_string();
                (sc.kernel.kind, crate::build::scene_domain(&sc, &file)?)
            }
            None => (KernelKind::default(), None),
        };
        let when = crate::output::snapshot_time(input)
            .map(|t| format!(" (t = {t:.5e})"))
            .unwrap_or_default();
        let name = input.file_name().map_or_else(
            || input.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        (state, kernel, format!("{name}{when}"), domain)
    } else {
        let ck = AnyCheckpoint::read(input)?;
        let scene = ck.source().parse()?;
        let file = ck.source().file.clone();
        let state = match &ck {
            AnyCheckpoint::D1(c) => checkpoint_columns::<1>(&scene, &file, c)?,
            AnyCheckpoint::D2(c) => checkpoint_columns::<2>(&scene, &file, c)?,
            AnyCheckpoint::D3(c) => checkpoint_columns::<3>(&scene, &file, c)?,
        };
        (
            state,
            scene.kernel.kind,
            format!("{} (checkpoint)", scene.scene.name),
            crate::build::scene_domain(&scene, &file)?,
        )
    };
    if let Some(d) = domain.as_ref().filter(|d| d.lo.len() != state.dim) {
        return Err(RunError::BadFile {
            path: input.to_path_buf(),
            message: format!(
                "the state is {}-D but the scene is {}-D",
                state.dim,
                d.lo.len()
            ),
        });
    }
    render_state(
        &state,
        field,
        kernel,
        out,
        &format!("{title}: {field}"),
        None,
        domain.as_ref(),
    )
}

fn checkpoint_columns<const D: usize>(
    scene: &Scene,
    file: &str,
    c: &RunCheckpoint<D>,
) -> Result<StateColumns, RunError>
where
    Dim<D>: Dimension<D>,
{
    let materials = crate::build::build_materials(scene, file)?;
    let n = c.particles.len();
    let (mut pr, mut cs) = (vec![0.0; n], vec![0.0; n]);
    fsisph_hydro::evaluate_eos(&c.particles, &materials, n, &mut pr, &mut cs).map_err(|e| {
        RunError::BadFile {
            path: PathBuf::from(file),
            message: e.to_string(),
        }
    })?;
    Ok(StateColumns::from_particles(&c.particles, &pr, &cs))
}

#[cfg(test)]
mod tests {
    use super::RunMinima;
    use sph_core::{MaterialId, ParticleInit, Particles, Vector};

    fn cloud(rho: &[f64], u: &[f64]) -> Particles<1> {
        let mut p = Particles::<1>::new();
        for (k, (&rho, &u)) in rho.iter().zip(u).enumerate() {
            p.push(ParticleInit {
                pos: Vector::<1>::new(k as f64),
                vel: Vector::<1>::zeros(),
                mass: 1.0,
                rho,
                u,
                h: 1.0,
                material: MaterialId(0),
            });
        }
        p
    }

    /// The minima follow the smallest values over the steps, only over the first n (real)
    /// particles, and keep the first step of a tie.
    #[test]
    fn run_minima_track_the_smallest_values_and_their_step() {
        let mut m = RunMinima::of(&cloud(&[1.0, 2.0, 0.1], &[3.0, 4.0, -9.0]), 2, 0);
        assert_eq!((m.rho, m.u, m.u_step), (1.0, 3.0, 0));
        m.update(&cloud(&[0.5, 2.0], &[-1.0, 4.0]), 2, 7);
        assert_eq!((m.rho, m.u, m.u_step), (0.5, -1.0, 7));
        m.update(&cloud(&[0.9, 2.0], &[-1.0, 0.0]), 2, 8);
        assert_eq!((m.rho, m.u, m.u_step), (0.5, -1.0, 7));
        m.update(&cloud(&[0.9, 0.2], &[2.0, -2.0]), 2, 9);
        assert_eq!((m.rho, m.u, m.u_step), (0.2, -2.0, 9));
    }
}

//! End-to-end runs: output contract, determinism across thread counts, bitwise resume,
//! failure handling and the Sod/Noh accuracy through the scene path.

use fsisph_runner::{AnyCheckpoint, RunError, RunOptions, RunOutcome, RunReport, resume, run};
use sph_io::scene::SceneSource;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

fn scene(name: &str, sets: &[&str]) -> SceneSource {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    SceneSource::read(path, sets.iter().map(|s| s.to_string()).collect()).unwrap()
}

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fsisph-runner-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn opts(out: &Path, threads: usize) -> RunOptions {
    RunOptions {
        out_dir: Some(out.to_path_buf()),
        threads: Some(threads),
        ..Default::default()
    }
}

fn finished(r: Result<RunOutcome, RunError>) -> RunReport {
    match r.unwrap() {
        RunOutcome::Finished(rep) => rep,
        o => panic!("not finished: {o:?}"),
    }
}

/// Sod at a quarter of the shipped resolution, to t = 0.05.
const SMALL_SOD: [&str; 3] = [
    "regions.0.n=[100]",
    "scene.end_time=0.05",
    "output.snapshot_every=0.02",
];

/// CSV-only snapshots are numbered by their place in time (0 at t = 0, 1 at 0.02, ...), the
/// same numbers the VTU series uses, so a directory listing sorts them by time. (They were all
/// `snapshot_00000_*` when no VTU series was written.)
#[test]
fn csv_only_snapshots_are_numbered_in_time_order() {
    let out = out_dir("csv-snapshots");
    let mut sets = SMALL_SOD.to_vec();
    sets.push("output.formats=[\"csv\"]");
    finished(run(&scene("sod.toml", &sets), opts(&out, 1)));
    let mut names: Vec<String> = std::fs::read_dir(out.join("snapshots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    let want = ["0.000000e0", "2.000000e-2", "4.000000e-2", "5.000000e-2"];
    assert_eq!(names.len(), want.len(), "{names:?}");
    for (k, (name, t)) in names.iter().zip(want).enumerate() {
        assert_eq!(name, &format!("snapshot_{k:05}_t{t}.csv"), "{names:?}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn output_contract_files_header_and_summary_keys() {
    let out = out_dir("contract");
    let rep = finished(run(&scene("sod.toml", &SMALL_SOD), opts(&out, 1)));
    let csv = std::fs::read_to_string(out.join("final.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "id,material,x,vx,mass,rho,u,P,cs,h");
    // 0.5/0.04 = 12.5 right-hand cells round to 13.
    assert_eq!(lines.count(), 100 + 13);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "steps",
        "end_time",
        "wall_seconds",
        "particles",
        "particle_steps_per_second",
        "energy_error_relative",
        "momentum_error",
    ] {
        assert!(
            json.get(key).is_some(),
            "summary.json lacks `{key}`: {json}"
        );
    }
    assert_eq!(json["particles"], 113);
    assert_eq!(json["end_time"], 0.05);
    assert_eq!(json["steps"].as_u64(), Some(rep.summary.steps));
    // Snapshots at 0, 0.02, 0.04 and the end, listed in the .pvd.
    let pvd = std::fs::read_to_string(out.join("snapshots/snapshot.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 4, "{pvd}");
    assert!(out.join("snapshots/snapshot_00003.vtu").exists());
    assert!(out.join("final_rho.png").exists());
    // Compatible energy: total energy conserved to round-off (walls do no work).
    assert!(
        rep.summary.energy_error_relative.abs() < 1e-12,
        "{}",
        rep.summary.energy_error_relative
    );
    assert!(rep.l1.contains_key("l1_rho"));
    // Every step of a fresh run is attributed to exactly one time-step criterion.
    let limited: f64 = rep
        .summary
        .extra
        .iter()
        .filter(|(k, _)| k.starts_with("dt_limit_") && k.ends_with("_steps"))
        .map(|(_, v)| *v)
        .sum();
    assert_eq!(limited, rep.summary.steps as f64, "{:?}", rep.summary.extra);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn strong_viscosity_steps_are_reported_as_limited_by_viscous_diffusion() {
    // Wendland C4 at n_per_h 2.5 with C_l = 2: K′C_l/n_per_h = 7.2, above the limit's 3, so
    // the viscous-diffusion criterion sets (nearly) every step; the shipped scene (C_l 1,
    // n_per_h 4) never hits it.
    let out = out_dir("viscous-limit");
    let strong = finished(run(
        &scene(
            "noh-planar.toml",
            &[
                "output.formats=[]",
                "kernel.n_per_h=2.5",
                "viscosity.c_l=2.0",
            ],
        ),
        opts(&out, 1),
    ));
    let n = |rep: &RunReport, k: &str| rep.summary.extra.get(k).copied().unwrap_or(0.0);
    let viscous = n(&strong, "dt_limit_viscous_diffusion_steps");
    assert!(
        viscous > 0.9 * strong.summary.steps as f64,
        "{:?}",
        strong.summary.extra
    );
    let shipped = finished(run(
        &scene("noh-planar.toml", &["output.formats=[]"]),
        opts(&out, 1),
    ));
    assert_eq!(n(&shipped, "dt_limit_viscous_diffusion_steps"), 0.0);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn one_and_two_threads_give_bitwise_identical_states() {
    // 2-D so that the pair loops are split across threads: a 24² Sedov box, a few steps.
    let sets = [
        "regions.0.n=[24,24]",
        "scene.end_time=0.002",
        "output.png=false",
        "output.formats=[]",
    ];
    let (a, b) = (out_dir("thr1"), out_dir("thr2"));
    finished(run(&scene("sedov-2d.toml", &sets), opts(&a, 1)));
    finished(run(&scene("sedov-2d.toml", &sets), opts(&b, 2)));
    let fa = std::fs::read(a.join("final.csv")).unwrap();
    let fb = std::fs::read(b.join("final.csv")).unwrap();
    assert!(fa == fb, "final.csv differs between 1 and 2 threads");
    // The file writes every float with round-trip precision, so equal bytes = equal bits.
    let _ = (std::fs::remove_dir_all(&a), std::fs::remove_dir_all(&b));
}

fn stop_and_resume(tag: &str, sets: &[&str]) {
    let full = out_dir(&format!("full-{tag}"));
    let rep = finished(run(&scene("sod.toml", sets), opts(&full, 2)));

    let part = out_dir(&format!("part-{tag}"));
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let o = RunOptions {
        out_dir: Some(part.clone()),
        threads: Some(2),
        // Stop once half the time has passed (Ctrl-C would do the same at any step).
        progress: Some(Box::new(move |p| {
            if p.time >= 0.5 * p.end_time {
                flag.store(true, Ordering::SeqCst);
            }
        })),
        stop: Some(stop),
    };
    let ck = match run(&scene("sod.toml", sets), o).unwrap() {
        RunOutcome::Stopped {
            checkpoint,
            time,
            steps,
        } => {
            assert!((0.025..0.05).contains(&time) && steps > 0 && steps < rep.summary.steps);
            checkpoint
        }
        o => panic!("did not stop: {o:?}"),
    };
    assert!(!part.join("final.csv").exists());
    // The checkpoint carries the scene and its overrides.
    let any = AnyCheckpoint::read(&ck).unwrap();
    assert_eq!(
        any.source().overrides,
        sets.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    );
    let resumed = finished(resume(
        &ck,
        RunOptions {
            threads: Some(1),
            ..Default::default()
        },
    ));
    assert_eq!(resumed.out_dir, part);
    assert_eq!(resumed.summary.steps, rep.summary.steps);
    let a = std::fs::read(full.join("final.csv")).unwrap();
    let b = std::fs::read(part.join("final.csv")).unwrap();
    assert!(
        a == b,
        "resumed final.csv differs from the uninterrupted run"
    );
    // The energy error is measured against the original initial state.
    assert_eq!(
        resumed.summary.energy_error_relative,
        rep.summary.energy_error_relative
    );
    let pvd = std::fs::read_to_string(part.join("snapshots/snapshot.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 4, "{pvd}");
    let _ = (
        std::fs::remove_dir_all(&full),
        std::fs::remove_dir_all(&part),
    );
}

#[test]
fn stop_then_resume_is_bitwise_identical_to_an_uninterrupted_run() {
    stop_and_resume("rk2", &SMALL_SOD);
}

#[test]
fn stop_then_resume_is_bitwise_identical_with_leapfrog() {
    let mut sets = SMALL_SOD.to_vec();
    sets.push("integrator.kind=\"leapfrog-kdk\"");
    stop_and_resume("kdk", &sets);
}

#[test]
fn a_failing_run_saves_the_last_good_state_and_the_diagnostic() {
    // dt_min far above any stable step: the first step collapses.
    let out = out_dir("fail");
    let sets = ["regions.0.n=[50]", "integrator.dt_min=0.01"];
    let e = run(&scene("sod.toml", &sets), opts(&out, 1)).unwrap_err();
    assert!(!e.is_input_error());
    let m = e.to_string();
    assert!(
        m.contains("simulation failed") && m.contains("below the minimum"),
        "{m}"
    );
    let diag = std::fs::read_to_string(out.join("error.txt")).unwrap();
    assert!(diag.contains("below the minimum"), "{diag}");
    // The checkpoint holds the state at t = 0 and can be read back.
    match AnyCheckpoint::read(&out.join("checkpoint.bin")).unwrap() {
        AnyCheckpoint::D1(c) => {
            assert_eq!(c.state.time, 0.0);
            assert_eq!(c.particles.len(), 56);
        }
        other => panic!("wrong dimension: {:?}", other.source().file),
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// A step that the end-of-step check rejects (here a negative specific energy) leaves the
/// simulation exactly at the start of that step, integrator state included (time, step count,
/// the derivatives the next predictor uses): so the failure checkpoint is the last good state
/// and resuming it repeats the failure bit for bit (same step, time, particle, position and
/// value). FSISPH's own-stress interface stops on the granite against 1 Pa gas case at step 3
/// (docs/results/extremes.md).
fn state_check_stop_and_resume(tag: &str, sets: &[&str]) {
    let out = out_dir(&format!("fail-check-{tag}"));
    let src = scene("extremes/scales.toml", sets);
    let first = run(&src, opts(&out, 1)).unwrap_err();
    let RunError::Simulation { message, .. } = &first else {
        panic!("{first}");
    };
    assert!(
        message.contains("negative specific internal energy"),
        "{message}"
    );
    let ck = out.join("checkpoint.bin");
    // The checkpoint's time and step are those the error names (the last good state).
    match AnyCheckpoint::read(&ck).unwrap() {
        AnyCheckpoint::D1(c) => {
            let named = format!("step {}, t = {}:", c.state.step, c.state.time);
            assert!(message.contains(&named), "{named} not in {message}");
        }
        other => panic!("wrong dimension: {:?}", other.source().file),
    }
    let again = resume(
        &ck,
        RunOptions {
            threads: Some(2),
            ..Default::default()
        },
    )
    .unwrap_err();
    let RunError::Simulation { message: m2, .. } = &again else {
        panic!("{again}");
    };
    assert_eq!(m2, message);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_run_stopped_by_the_state_check_resumes_to_the_same_failure() {
    state_check_stop_and_resume("rk2", &["integrator.step_retries=0"]);
}

#[test]
fn a_leapfrog_run_stopped_by_the_state_check_resumes_to_the_same_failure() {
    state_check_stop_and_resume(
        "kdk",
        &[
            "integrator.kind=\"leapfrog-kdk\"",
            "integrator.step_retries=0",
        ],
    );
}

/// With 10 retries (the reference code's count, each halving Δt; spec §4.1) the same case
/// runs to its end:
/// the rejected attempts are counted in the summary and the run conserves energy to
/// round-off. (Its kept states still pass the check only within the negative-energy
/// tolerance: docs/results/extremes.md flags it `survived, u < 0`.) Retries are
/// deterministic: runs on 1 and 2 threads give the same bytes.
#[test]
fn rejected_steps_are_retried_with_half_the_step() {
    let (a, b) = (out_dir("retry-a"), out_dir("retry-b"));
    let src = scene(
        "extremes/scales.toml",
        &["output.formats=[\"csv\"]", "integrator.step_retries=10"],
    );
    let ra = finished(run(&src, opts(&a, 1)));
    let rb = finished(run(&src, opts(&b, 2)));
    let retried = ra.summary.extra["retried_steps"];
    assert!(retried >= 1.0, "{:?}", ra.summary.extra);
    assert_eq!(rb.summary.extra["retried_steps"], retried);
    assert!(ra.summary.energy_error_relative.abs() < 1e-12);
    let fa = std::fs::read(a.join("final.csv")).unwrap();
    let fb = std::fs::read(b.join("final.csv")).unwrap();
    assert!(fa == fb, "final.csv differs between 1 and 2 threads");
    let _ = (std::fs::remove_dir_all(&a), std::fs::remove_dir_all(&b));
}

#[test]
fn sod_through_the_scene_meets_the_validation_gates() {
    // The shipped scene at full resolution (N_L = 400): gates of validation.md §1.4,
    // mean |error| over [0.1, 0.9] against the exact Riemann solution.
    let out = out_dir("sodgate");
    let rep = finished(run(
        &scene("sod.toml", &["output.formats=[]"]),
        opts(&out, 2),
    ));
    let l1 = &rep.l1;
    eprintln!("sod L1: {l1:?}");
    assert!(l1["l1_rho"] < 0.0075, "{l1:?}");
    assert!(l1["l1_p"] < 0.008, "{l1:?}");
    assert!(l1["l1_v"] < 0.016, "{l1:?}");
    // Walls push with the initial pressures until a wave arrives (none does by t = 0.2):
    // ΔP_x = (P_L − P_R) t = 0.9 · 0.2 = 0.18 (to the viscous/ghost transient, 1e-6).
    let dp = rep.summary.extra["momentum_error_absolute"];
    assert!((dp - 0.18).abs() < 1e-6, "ΔP = {dp}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn noh_through_the_scene_meets_the_validation_gates() {
    // validation.md §3.4: ρ L1 (integral norm over [0.05, 0.35]) < 0.10, v L1 < 0.04.
    let out = out_dir("noh");
    let rep = finished(run(
        &scene("noh-planar.toml", &["output.formats=[]"]),
        opts(&out, 2),
    ));
    let l1 = &rep.l1;
    eprintln!("noh L1: {l1:?}");
    assert!(l1["l1_rho"] < 0.10, "{l1:?}");
    assert!(l1["l1_v"] < 0.04, "{l1:?}");
    assert!(rep.summary.energy_error_relative.abs() < 1e-12);
    std::fs::remove_dir_all(&out).unwrap();
}

/// The mid-step time-step check (`integrator.dt_check_fraction`, the reference's
/// `allowDtCheck`): with the strictest fraction, 1, every step whose own evaluation votes
/// less than the step taken is retried at half the step, so a Sod run retries some steps and
/// still finishes conserving energy; without retries the first such step stops the run with
/// a diagnostic that names the check; with the check off (the default) nothing is retried.
#[test]
fn the_mid_step_time_step_check_retries_steps_whose_vote_falls() {
    let out = out_dir("dtcheck");
    let mut sets = SMALL_SOD.to_vec();
    sets.push("integrator.dt_check_fraction=1.0");
    sets.push("integrator.step_retries=10");
    let strict = finished(run(&scene("sod.toml", &sets), opts(&out, 1)));
    let retried = strict.summary.extra["retried_steps"];
    assert!(retried >= 1.0, "{:?}", strict.summary.extra);
    assert!(strict.summary.energy_error_relative.abs() < 1e-12);
    let plain = finished(run(&scene("sod.toml", &SMALL_SOD), opts(&out, 1)));
    assert_eq!(plain.summary.extra["retried_steps"], 0.0);
    assert!(strict.summary.steps > plain.summary.steps);
    sets.push("integrator.step_retries=0");
    let e = run(&scene("sod.toml", &sets), opts(&out, 1)).unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("the step's own evaluation votes") && m.contains("below 1 × the step"),
        "{m}"
    );
    assert!(out.join("checkpoint.bin").is_file());
    std::fs::remove_dir_all(&out).unwrap();
}

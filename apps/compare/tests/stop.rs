//! A stopped comparison (Ctrl-C) leaves one checkpoint per formulation; resuming them with
//! the runner and rebuilding with `report_only` gives the full comparison.

use compare::{CompareOptions, Outcome, Schedule, compare};
use fsisph_runner::{RunOptions, RunOutcome, resume};
use sph_io::scene::SceneSource;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// A shipped scene with `--set` overrides.
fn shipped(file: &str, overrides: &[&str]) -> SceneSource {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(file);
    SceneSource::read(&path, overrides.iter().map(|s| s.to_string()).collect()).unwrap()
}

/// Compare on 2 threads into `dir`, expecting it to finish: the report and the failed runs.
fn finished(
    source: &SceneSource,
    dir: &std::path::Path,
) -> (compare::Report, Vec<(String, String)>) {
    let opts = CompareOptions {
        threads: Some(2),
        ..CompareOptions::new(dir)
    };
    match compare(source, &opts, &|_| None).unwrap() {
        Outcome::Finished { report, failed, .. } => (*report, failed),
        _ => panic!("the comparison stopped"),
    }
}

/// An empty temporary directory named after the test.
fn fresh_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("compare-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn stopped_runs_resume_and_report_only_completes_the_comparison() {
    let source = shipped("sod.toml", &["regions.0.n=[50]", "scene.end_time=0.02"]);
    let dir = fresh_dir("stop");
    for schedule in [Schedule::Sequential, Schedule::Concurrent] {
        // The flag is already set: every run checkpoints before its first step.
        let opts = CompareOptions {
            threads: Some(2),
            schedule,
            stop: Some(Arc::new(AtomicBool::new(true))),
            ..CompareOptions::new(&dir)
        };
        let Outcome::Stopped {
            checkpoints,
            finished,
            ..
        } = compare(&source, &opts, &|_| None).unwrap()
        else {
            panic!("{schedule}: expected a stop");
        };
        assert!(finished.is_empty());
        let names: Vec<&str> = checkpoints.iter().map(|(f, _)| f.as_str()).collect();
        assert_eq!(names, ["sph", "psph", "fsisph"], "{schedule}");
        for (f, ck) in &checkpoints {
            assert_eq!(ck, &dir.join(f).join("checkpoint.bin"));
        }
        // Nothing to report yet: report_only names the missing summary.
        let e = compare(
            &source,
            &CompareOptions {
                report_only: true,
                ..CompareOptions::new(&dir)
            },
            &|_| None,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("summary.json") && e.contains("--report-only"),
            "{e}"
        );
        // The path is named once, not repeated by the OS error it wraps.
        assert_eq!(e.matches("summary.json").count(), 1, "{e}");
    }
    let opts = CompareOptions::new(&dir);
    let checkpoints: Vec<PathBuf> = opts
        .formulations
        .iter()
        .map(|f| dir.join(f).join("checkpoint.bin"))
        .collect();
    for ck in &checkpoints {
        let o = resume(
            ck,
            RunOptions {
                threads: Some(1),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(matches!(o, RunOutcome::Finished(_)));
    }
    let report_only = CompareOptions {
        report_only: true,
        ..opts
    };
    let Outcome::Finished { report, failed, .. } =
        compare(&source, &report_only, &|_| None).unwrap()
    else {
        panic!("report_only does not run");
    };
    assert!(failed.is_empty());
    assert_eq!(report.runs.len(), 3);
    for r in &report.runs {
        assert!(r.steps > 0 && (r.end_time - 0.02).abs() < 1e-12, "{r:?}");
        assert!(r.l1.contains_key("l1_rho"));
    }
    assert!(dir.join("rho.png").is_file() && dir.join("report.md").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `resume`: a stopped comparison continues from its checkpoints (a finished run is kept, a
/// checkpointed one continues, a missing one starts) and ends with the same final states as an
/// uninterrupted comparison, bitwise; a directory of another set-up is refused.
#[test]
fn resume_continues_a_stopped_comparison_bitwise() {
    let source = shipped("sod.toml", &["regions.0.n=[50]", "scene.end_time=0.02"]);
    let base = fresh_dir("resume");
    let (whole, parts) = (base.join("whole"), base.join("parts"));
    let Outcome::Finished { failed, .. } = compare(
        &source,
        &CompareOptions {
            threads: Some(2),
            ..CompareOptions::new(&whole)
        },
        &|_| None,
    )
    .unwrap() else {
        panic!("the uninterrupted comparison stopped");
    };
    assert!(failed.is_empty());
    // Stopped before the first step: three checkpoints at t = 0.
    let stopped = CompareOptions {
        threads: Some(2),
        stop: Some(Arc::new(AtomicBool::new(true))),
        ..CompareOptions::new(&parts)
    };
    assert!(matches!(
        compare(&source, &stopped, &|_| None).unwrap(),
        Outcome::Stopped { .. }
    ));
    // SPH finishes on its own (kept by resume); PSPH's directory is removed (started again).
    let sph = resume(
        &parts.join("sph").join("checkpoint.bin"),
        RunOptions {
            threads: Some(1),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(matches!(sph, RunOutcome::Finished(_)));
    let sph_summary = std::fs::read(parts.join("sph").join("summary.json")).unwrap();
    std::fs::remove_dir_all(parts.join("psph")).unwrap();
    let resumed = CompareOptions {
        threads: Some(2),
        resume: true,
        ..CompareOptions::new(&parts)
    };
    let Outcome::Finished { report, failed, .. } = compare(&source, &resumed, &|_| None).unwrap()
    else {
        panic!("resume stopped");
    };
    assert!(failed.is_empty());
    let names: Vec<&str> = report.runs.iter().map(|r| r.formulation.as_str()).collect();
    assert_eq!(names, ["sph", "psph", "fsisph"]);
    // The kept run was not run again.
    assert_eq!(
        std::fs::read(parts.join("sph").join("summary.json")).unwrap(),
        sph_summary
    );
    for f in ["sph", "psph", "fsisph"] {
        let a = std::fs::read(whole.join(f).join("final.csv")).unwrap();
        let b = std::fs::read(parts.join(f).join("final.csv")).unwrap();
        assert!(a == b, "{f}: resumed final state differs");
    }
    // Another set-up in the same directory: the checkpoint is refused, naming it.
    let stopped_again = CompareOptions {
        threads: Some(2),
        stop: Some(Arc::new(AtomicBool::new(true))),
        ..CompareOptions::new(&parts)
    };
    assert!(matches!(
        compare(&source, &stopped_again, &|_| None).unwrap(),
        Outcome::Stopped { .. }
    ));
    let other = shipped("sod.toml", &["regions.0.n=[60]", "scene.end_time=0.02"]);
    let e = compare(&other, &resumed, &|_| None).unwrap_err();
    let msg = e.to_string();
    assert!(
        e.is_input_error() && msg.contains("--resume") && msg.contains("checkpoint.bin"),
        "{msg}"
    );
    std::fs::remove_dir_all(&base).unwrap();
}

/// A formulation that stops part-way is a result, not a gap: the report lists it with its
/// error, keeps the diagnostics it wrote before it stopped and plots them beside the
/// finished runs'; the rerun that failed left no stale `summary.json` for `--report-only`
/// to mistake for a finished run.
#[test]
fn a_run_that_stops_is_reported_with_its_error_and_diagnostics() {
    let set = |extra: &[&str]| {
        let mut o = vec![
            "setup.nx=64",
            "setup.ny=16",
            "scene.end_time=0.1",
            "output.diagnostics_every=0.05",
            "output.snapshot_every=1",
            "output.formats=[]",
        ];
        o.extend_from_slice(extra);
        shipped("blob.toml", &o)
    };
    let source = set(&[]);
    let dir = fresh_dir("failed");
    let (report, failed) = finished(&source, &dir);
    assert!(failed.is_empty() && report.failed.is_empty());
    assert!(dir.join("psph").join("summary.json").is_file());
    // PSPH again in the same directory, now with a time-step floor it cannot meet: the run
    // samples its diagnostics at t = 0 and stops at the first step.
    let e = fsisph_runner::run(
        &set(&["integrator.dt_min=1e3"]),
        RunOptions {
            threads: Some(1),
            out_dir: Some(dir.join("psph")),
            ..Default::default()
        },
    )
    .unwrap_err();
    let psph = dir.join("psph");
    assert!(psph.join("error.txt").is_file(), "{e}");
    assert!(!psph.join("summary.json").exists() && !psph.join("final.csv").exists());
    let Outcome::Finished { report, failed, .. } = compare(
        &source,
        &CompareOptions {
            report_only: true,
            ..CompareOptions::new(&dir)
        },
        &|_| None,
    )
    .unwrap() else {
        panic!("report_only does not run");
    };
    let names: Vec<&str> = report.runs.iter().map(|r| r.formulation.as_str()).collect();
    assert_eq!(names, ["sph", "fsisph"]);
    assert_eq!(failed.len(), 1);
    assert_eq!(failed[0].0, "psph");
    assert!(failed[0].1.contains("below the minimum"), "{}", failed[0].1);
    let f = &report.failed[0];
    assert_eq!((f.formulation.as_str(), f.label.as_str()), ("psph", "PSPH"));
    let cloud = &f.diagnostics["cloud_fraction"];
    assert_eq!((cloud.last.t, cloud.last.value), (0.0, 1.0));
    assert_eq!(report.runs[0].diagnostics["cloud_fraction"].last.t, 0.1);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.contains("## Runs that did not finish")
            && md.contains("| PSPH (stopped) | 1.000000e0 (0) |"),
        "{md}"
    );
    assert!(
        dir.join(&report.diagnostic_images["cloud_fraction"])
            .is_file()
    );
    // The run path gives the same entry from the runner's error (its error.txt is part of it).
    let again = compare::analyse(
        &source,
        &source.parse().unwrap(),
        &dir,
        &["sph".into(), "fsisph".into()],
        &[("psph".into(), e.to_string())],
        "rho",
        Schedule::Sequential,
    )
    .unwrap();
    assert_eq!(again.failed[0].diagnostics, report.failed[0].diagnostics);
    assert!(again.failed[0].error.contains(&report.failed[0].error));
    // A run rejected before it started wrote nothing here: an older error.txt's diagnostics
    // are not its own.
    let rejected = compare::analyse(
        &source,
        &source.parse().unwrap(),
        &dir,
        &["sph".into(), "fsisph".into()],
        &[("psph".into(), "psph: rejected up front".into())],
        "rho",
        Schedule::Sequential,
    )
    .unwrap();
    assert!(rejected.failed[0].diagnostics.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A formulation that rejects the scene up front (PSPH and a stiffened-gas water) is a failed
/// run of the comparison: listed with the reason, no diagnostics, the others compared.
#[test]
fn a_rejected_formulation_is_listed_and_the_others_are_compared() {
    let source = shipped(
        "water-air-tube.toml",
        &[
            "regions.0.n=[100]",
            "regions.1.n=[6]",
            "scene.end_time=2e-6",
        ],
    );
    let dir = fresh_dir("rejected");
    let (report, failed) = finished(&source, &dir);
    let names: Vec<&str> = report.runs.iter().map(|r| r.formulation.as_str()).collect();
    assert_eq!(names, ["sph", "fsisph"]);
    assert_eq!(failed.len(), 1);
    let f = &report.failed[0];
    assert_eq!(f.formulation, "psph");
    assert!(
        f.error.contains("water") && f.error == failed[0].1.trim(),
        "{}",
        f.error
    );
    assert!(f.diagnostics.is_empty());
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains(&format!("- **PSPH**: {}", f.error)), "{md}");
    assert!(
        md.contains("Left out of the table and the image.\n"),
        "{md}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

//! A stopped comparison (Ctrl-C) leaves one checkpoint per formulation; resuming them with
//! the runner and rebuilding with `report_only` gives the full comparison.

use compare::{CompareOptions, Outcome, Schedule, compare};
use fsisph_runner::{RunOptions, RunOutcome, resume};
use sph_io::scene::SceneSource;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

#[test]
fn stopped_runs_resume_and_report_only_completes_the_comparison() {
    let sod = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sod.toml");
    let source = SceneSource::read(
        &sod,
        vec!["regions.0.n=[50]".into(), "scene.end_time=0.02".into()],
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("compare-stop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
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

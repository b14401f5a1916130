//! Stability at the extremes (issue 7), CI-sized: every case of `compare::extremes::CASES`
//! for SPH, PSPH and FSISPH must survive, stop with a diagnostic and a checkpoint, or be
//! rejected up front, never break the contract silently; the runs measured to survive must
//! keep surviving, and where an exact answer exists it is checked.

use compare::extremes::{CASES, CaseResult, Verdict, run_all};
use std::path::PathBuf;
use std::process::Command;

fn scene_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("compare-extremes-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn get<'a>(rs: &'a [CaseResult], case: &str, f: &str) -> &'a CaseResult {
    rs.iter()
        .find(|r| r.case == case && r.formulation == f)
        .unwrap_or_else(|| panic!("no result for {case}/{f}"))
}

/// Runs measured to survive at CI size (2026-12-16, docs/results/extremes.md): a change that
/// makes one of them stop is a regression. (The other runs stop with a diagnostic; they may
/// start surviving.)
const SURVIVORS: &[(&str, &[&str])] = &[
    ("contact-1000", &["sph", "fsisph"]),
    ("contact-10000", &["sph", "fsisph"]),
    ("mach-100", &["sph", "psph", "fsisph"]),
    ("mach-1000", &["sph", "fsisph"]),
    ("vacuum-123", &["sph", "psph", "fsisph"]),
    ("vacuum-3", &["sph", "psph", "fsisph"]),
    ("gas-on-basalt", &["fsisph"]),
    ("water-air-1e4", &["sph", "fsisph"]),
    ("scales", &["sph"]),
    // FSISPH survives the 1e10 Pa / 1 Pa case with the averaged interface stress (its own-stress
    // default stops at step 3).
    ("scales-averaged", &["sph", "fsisph"]),
    ("open-stream", &["sph", "psph", "fsisph"]),
];

#[test]
fn every_extreme_case_survives_or_stops_cleanly_and_matches_the_exact_answer() {
    let out = tmp("all");
    let fs: Vec<String> = ["sph", "psph", "fsisph"].map(String::from).to_vec();
    let rs = run_all(CASES, &fs, &scene_dir(), true, &out, 2, &|_| {});
    assert_eq!(rs.len(), CASES.len() * 3);
    for r in &rs {
        // The contract: no silent failure. A stop left its checkpoint and diagnostic (the
        // verdict is `Failed` otherwise).
        assert!(
            !matches!(r.verdict, Verdict::Failed { .. }),
            "{}/{}: {:?}",
            r.case,
            r.formulation,
            r.verdict
        );
        if let Verdict::Stopped { message, .. } = &r.verdict {
            assert!(
                message.contains("particle") && message.contains("step"),
                "a stop must name the particle and the step: {message}"
            );
            let dir = out.join(&r.case).join(&r.formulation);
            assert!(dir.join("checkpoint.bin").is_file() && dir.join("error.txt").is_file());
        }
        // PSPH rejects every non-ideal EOS up front, naming itself and the material.
        if let Verdict::Rejected { message } = &r.verdict {
            assert_eq!(r.formulation, "psph", "{}: {message}", r.case);
            assert!(
                message.contains("psph") && message.contains("gamma-law"),
                "{message}"
            );
        }
    }
    for (case, fs) in SURVIVORS {
        for f in *fs {
            let r = get(&rs, case, f);
            assert_eq!(r.verdict, Verdict::Survived, "{case}/{f}: {:?}", r.verdict);
            // Survival includes exact mass and round-off energy (checked by the verdict);
            // restated here so a change of the verdict logic cannot drop them.
            assert_eq!(r.mass_change, Some(0.0));
            // (The open stream's energy is not a closed total: fluxes through the planes.)
            if *case != "open-stream" {
                assert!(r.energy_error_relative.unwrap().abs() < 1e-12);
            }
            assert!(r.min_rho.unwrap() > 0.0 && r.min_u.unwrap() >= -1e-3);
        }
    }
    // The run's minima (after every step) are recorded for every finished run and bound the
    // final state's; `survived` means u ≥ 0 at every step, not only at the end.
    for r in &rs {
        if matches!(
            r.verdict,
            Verdict::Survived | Verdict::SurvivedNegativeEnergy { .. }
        ) {
            let (ru, fu) = (r.min_u_run.unwrap(), r.min_u.unwrap());
            assert!(
                ru <= fu,
                "{}/{}: run min u {ru} > final {fu}",
                r.case,
                r.formulation
            );
            assert!(r.min_rho_run.unwrap() <= r.min_rho.unwrap());
            assert!(r.min_u_step.unwrap() <= r.steps.unwrap());
            if r.verdict == Verdict::Survived {
                assert!(ru >= 0.0, "{}/{}: {ru}", r.case, r.formulation);
            }
        }
    }
    // At-rest contacts: FSISPH keeps the 1000:1 and 10^4:1 interfaces at rest to the static
    // interface gate of issue 5 (max |v| < 1e-3 c) and the pressure within 1 % (measured
    // 3e-6 c and 2e-4: the gates leave 300x and 50x for platform round-off and set-up changes
    // that are still physically fine).
    for case in ["contact-1000", "contact-10000"] {
        let e = &get(&rs, case, "fsisph").errors;
        assert!(e["max_v_over_cs"] < 1e-3, "{case}: {e:?}");
        assert!(e["max_dp_over_p0"] < 1e-2, "{case}: {e:?}");
    }
    // Classic SPH at 1000:1 is measured, not gated, except that it must be far worse than
    // FSISPH (its pressure blip is O(100) P0: the density sum smears the jump).
    assert!(
        get(&rs, "contact-1000", "sph").errors["max_dp_over_p0"]
            > 100.0 * get(&rs, "contact-1000", "fsisph").errors["max_dp_over_p0"]
    );
    // Mach 100 and 1000 collisions: L1(ρ) against the exact Noh solution under the planar-Noh
    // gate of scenes/noh-planar.toml (0.10, integral norm; measured 0.040-0.055 at 50
    // particles to t = 0.3).
    for case in ["mach-100", "mach-1000"] {
        for f in ["sph", "fsisph"] {
            let l1 = get(&rs, case, f).errors["l1_rho"];
            assert!(l1 < 0.10, "{case}/{f}: L1(ρ) {l1}");
        }
    }
    // Near-vacuum rarefactions: the emptied centre's density and the fans against the exact
    // Riemann solution, mean |error| over [0.2, 0.8] below 0.05, i.e. 5 % of the initial
    // density (measured 0.0005-0.032 at 120 particles; SPH's kernel smooths the fans more
    // gently than the formulations with interface terms).
    for case in ["vacuum-123", "vacuum-3"] {
        for f in ["sph", "psph", "fsisph"] {
            let l1 = get(&rs, case, f).errors["l1_rho"];
            assert!(l1 < 0.05, "{case}/{f}: L1(ρ) {l1}");
        }
    }
    // Open boundaries: the uniform stream stays uniform within 1 % in ρ, v and P (the gate
    // of sph-integrators/tests/open_boundaries.rs; measured 1.2e-4-1.9e-4 after 2367 steps,
    // 1.4e-4-1.8e-4 after 23 665 steps in the full case), and every initial particle has been
    // replaced by inflow particles of the same mass.
    for f in ["sph", "psph", "fsisph"] {
        let r = get(&rs, "open-stream", f);
        for key in ["max_drho", "max_dv", "max_dp"] {
            assert!(r.errors[key] < 1e-2, "{f}: {:?}", r.errors);
        }
        assert!(r.steps.unwrap() > 2000);
        assert!(r.entered.unwrap() >= 100 && r.left.unwrap() >= 100, "{r:?}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_extremes_command_writes_its_tables() {
    let out = tmp("cli");
    let o = Command::new(env!("CARGO_BIN_EXE_compare"))
        .args(["--extremes", "--quick", "--formulations", "fsisph", "--out"])
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let md = std::fs::read_to_string(out.join("extremes.md")).unwrap();
    assert!(md.contains("| contact-1000 | — | — | survived |"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("extremes.json")).unwrap()).unwrap();
    assert_eq!(json.as_array().unwrap().len(), CASES.len());
    assert_eq!(json[0]["verdict"], "survived");
    // --quick without --extremes is an input error (exit 2), not a silent full run.
    let bad = Command::new(env!("CARGO_BIN_EXE_compare"))
        .args(["--quick"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&out);
}

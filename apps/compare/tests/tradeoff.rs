//! The speed/accuracy ladders (issue 7) on CI-sized rungs: every problem's error is measured
//! against its exact or reference answer, the table and the Pareto plots are written, and a
//! second invocation reuses the cached runs.

use compare::tradeoff::{
    Metric, TradeoffOptions, markdown, pareto_plot, problems, recommendations, run_tradeoff,
};
use std::path::PathBuf;

fn scene_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

#[test]
fn ladders_measure_every_problem_and_reuse_their_runs() {
    let out = std::env::temp_dir().join(format!("compare-tradeoff-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    // The shipped ladders with their first rung, shrunk where that rung is still large.
    let mut list = problems();
    for p in &mut list {
        p.rungs.truncate(1);
        p.kernel_rungs = p.kernel_rungs.min(1);
        match p.name {
            "sedov-2d" => p.rungs[0] = ("24^2".into(), 576, vec!["regions.0.n=[24, 24]".into()]),
            "kh-mcnally" => {
                p.rungs[0] = (
                    "16^2".into(),
                    256,
                    vec!["setup.n=16".into(), "scene.end_time=0.3".into()],
                );
            }
            _ => {}
        }
    }
    // Sod keeps its four kernels (one rung each); the others one kernel.
    for p in &mut list {
        if p.name != "sod" {
            p.kernels.truncate(1);
        }
    }
    let opts = TradeoffOptions {
        formulations: vec!["sph".into(), "fsisph".into()],
        threads: 1,
        max_particles: 0,
        quick: false,
    };
    let (rows, skipped) = run_tradeoff(&list, &scene_dir(), &out, &opts, &|_| {});
    assert!(skipped.is_empty());
    // Sod: 4 kernels × 2 formulations; the other four problems 2 each.
    assert_eq!(rows.len(), 8 + 4 * 2, "{rows:#?}");
    for r in &rows {
        assert!(r.failure.is_none(), "{r:?}");
        assert!(r.error.is_finite() && r.error >= 0.0, "{r:?}");
        assert!(r.particles > 0 && r.steps > 0 && r.wall_seconds > 0.0);
        let expect = r.wall_seconds * r.threads as f64 * 1e6 / (r.particles * r.steps) as f64;
        assert!((r.core_us_per_particle_step - expect).abs() <= 1e-9 * expect);
    }
    let get = |p: &str, f: &str, k: &str| {
        rows.iter()
            .find(|r| r.problem == p && r.formulation == f && r.kernel == k)
            .unwrap()
    };
    // Sod N_L = 100: L1(ρ) against the exact Riemann solution within the classic-SPH gate of
    // validation.md §1.4 scaled to N_L = 100 (0.0075 at N_L = 400, order ~0.6: ×2.3 → 0.017;
    // measured 0.0135–0.0156 with Wendland C4), and each kernel within twice that.
    for f in ["sph", "fsisph"] {
        assert!(get("sod", f, "wendland-c4").error < 0.017);
        for k in ["wendland-c2", "wendland-c6", "cubic-spline"] {
            assert!(
                get("sod", f, k).error < 0.034,
                "{k}: {:?}",
                get("sod", f, k)
            );
        }
        // L1(P) and L1(v) are kept beside the headline error.
        assert!(get("sod", f, "wendland-c4").metrics.contains_key("l1_p"));
    }
    // Noh N = 100: under the scene's gate (0.10; measured 0.021–0.023).
    assert!(get("noh-planar", "sph", "wendland-c4").error < 0.10);
    // Sedov 24²: the densest bin within 25 % of the exact shock radius (at 24² the bins are
    // 1/24 = 11 % of R_s wide and the shock is smeared over ~2 h), with ρ_peak > 1.5
    // (exact 4; SPH at 24² reaches ~2).
    let s = get("sedov-2d", "fsisph", "wendland-c4");
    assert!(s.error < 0.25 && s.metrics["peak_rho"] > 1.5, "{s:?}");
    // KH: M is measured (its error is against 0.148 at t = 1.5; at t = 0.3 on 16² it is
    // only required to be a number in [0, 1]).
    let m = get("kh-mcnally", "sph", "wendland-c4").metrics["M"];
    assert!((0.0..1.0).contains(&m), "{m}");
    // Water–air at 250 + 15: the star pressure within 40 % (measured 25–32 % at this
    // resolution, 2–4 % at 1000 + 60).
    assert!(get("water-air-tube", "fsisph", "wendland-c4").error < 0.4);
    assert!(list.iter().any(|p| p.metric == Metric::StarPressure));

    // The table and the plots.
    let md = markdown(&rows, &skipped, "test");
    assert!(
        md.contains("| sod | cubic-spline | N_L=100 | FSISPH |"),
        "{md}"
    );
    for p in &list {
        let png = out.join(format!("pareto-{}.png", p.name));
        pareto_plot(&rows, p, &png).unwrap();
        assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    }

    // The recommendation table: one row per problem and target; a target that no run
    // reaches says so (the water–air tube at 250 + 15 is 25–32 % off, its targets are 10 %
    // and 3 %), one that is reached names the cheapest run under it (the Sedov targets 5 %
    // and 2 %: the 24² runs are measured above, each row must then name a run or "none").
    let rec = recommendations(&rows, &list);
    let n_targets: usize = list.iter().map(|p| p.targets.len()).sum();
    assert_eq!(rec.lines().count(), 2 + n_targets, "{rec}");
    assert!(
        rec.contains("| water-air-tube | \\|p̄ − p*\\|/p* ≤ 0.1 | none of the measured runs |"),
        "{rec}"
    );
    // Sedov at 24²: each target row names the cheapest run under it, if any.
    for t in [0.05, 0.02] {
        let best = rows
            .iter()
            .filter(|r| r.problem == "sedov-2d" && r.error <= t)
            .min_by(|a, b| a.wall_seconds.total_cmp(&b.wall_seconds));
        let row = rec
            .lines()
            .find(|l| l.starts_with(&format!("| sedov-2d | \\|R_peak − R_s\\|/R_s ≤ {t} |")))
            .unwrap();
        match best {
            Some(r) => assert!(
                row.contains(&format!("{}, {}", r.kernel, r.resolution)),
                "{row}"
            ),
            None => assert!(row.contains("none"), "{row}"),
        }
    }

    // A second invocation reads the cached runs: the same rows, wall times included.
    let (again, _) = run_tradeoff(&list, &scene_dir(), &out, &opts, &|_| {});
    assert_eq!(again, rows);
    let _ = std::fs::remove_dir_all(&out);
}

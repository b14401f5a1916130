//! End-to-end tests of the `compare` binary: a tiny 1-D Sod tube and a tiny two-material
//! 2-D scene with all three formulations, diagnostics plots, `--report-only`, and errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn compare(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_compare"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn repo(rel: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
        .display()
        .to_string()
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("compare-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Decode a PNG into (width, height, RGB bytes).
fn png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut dec = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; dec.output_buffer_size().unwrap()];
    let info = dec.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn report(dir: &Path) -> serde_json::Value {
    let t = std::fs::read_to_string(dir.join("report.json")).unwrap();
    serde_json::from_str(&t).unwrap()
}

/// The checks every finished comparison of all three formulations must pass.
fn check_runs(dir: &Path, r: &serde_json::Value, particles: u64) {
    assert_eq!(r["schema"], "fsisph-compare/1");
    let runs = r["runs"].as_array().unwrap();
    let names: Vec<&str> = runs
        .iter()
        .map(|x| x["formulation"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["sph", "psph", "fsisph"]);
    for (run, label) in runs.iter().zip(["SPH", "PSPH", "FSISPH"]) {
        let f = run["formulation"].as_str().unwrap();
        for file in ["final.csv", "summary.json"] {
            assert!(dir.join(f).join(file).is_file(), "{f}/{file}");
        }
        assert_eq!(run["label"], label);
        assert_eq!(run["particles"].as_u64().unwrap(), particles);
        assert!(run["steps"].as_u64().unwrap() > 0);
        let cost = run["core_us_per_particle_step"].as_f64().unwrap();
        assert!(cost.is_finite() && cost > 0.0, "{f}: cost {cost}");
        // The definition, from the run's own numbers.
        let (w, th, n, s) = (
            run["wall_seconds"].as_f64().unwrap(),
            run["threads"].as_f64().unwrap(),
            run["particles"].as_f64().unwrap(),
            run["steps"].as_f64().unwrap(),
        );
        assert!((cost - w * th * 1e6 / (n * s)).abs() <= 1e-9 * cost, "{f}");
        for k in ["energy_error_relative", "momentum_error", "wall_seconds"] {
            assert!(run[k].as_f64().unwrap().is_finite(), "{f}: {k}");
        }
        // Each run really used its formulation.
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(f).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(summary["formulation"], f);
    }
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for label in ["| SPH |", "| PSPH |", "| FSISPH |"] {
        assert!(md.contains(label), "{md}");
    }
}

#[test]
fn sod_1d_all_formulations_profile_and_report() {
    let out = tmp("sod");
    let o = compare(&[
        &repo("scenes/sod.toml"),
        "--set",
        "regions.0.n=[100]",
        "--set",
        "scene.end_time=0.05",
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(&format!("results in {}", out.display())),
        "{stdout}"
    );
    let r = report(&out);
    // 100 particles on the left, 13 mass-matched on the right.
    check_runs(&out, &r, 113);
    assert_eq!(r["dimension"], 1);
    assert_eq!(r["field"], "rho");
    // The default schedule: concurrent, 2 threads split over 3 runs, one each.
    assert_eq!(r["schedule"], "concurrent");
    // Sod has an exact solution: L1 errors, finite and small-ish, for every run.
    for run in r["runs"].as_array().unwrap() {
        assert_eq!(run["threads"], 1);
        let l1 = run["l1"]["l1_rho"].as_f64().unwrap();
        assert!(l1.is_finite() && l1 > 0.0 && l1 < 0.1, "{l1}");
    }
    let (w, h, data) = png(&out.join("rho.png"));
    assert_eq!((w, h), (900, 600));
    // The three runs' particle colours are all there.
    for c in (0..3).map(sph_io::series_colour) {
        let n = data.chunks_exact(3).filter(|p| *p == c).count();
        assert!(n > 50, "colour {c:?}: {n} pixels");
    }
    assert!(
        r["notes"][0]
            .as_str()
            .unwrap()
            .contains("no run wrote diagnostics.csv")
    );
    std::fs::remove_dir_all(&out).unwrap();
}

const TWO_GAS: &str = r#"
[scene]
name = "two-gas"
description = "two gases at one pressure, side by side"
dim = 2
end_time = 0.01

[domain]
lo = [0.0, 0.0]
hi = [1.0, 0.5]
periodic = [true, true]

[[materials]]
name = "heavy"
eos = { type = "gamma-law", gamma = 1.4 }

[[materials]]
name = "light"
eos = { type = "gamma-law", gamma = 1.4 }

[[regions]]
material = "heavy"
shape = { type = "box", lo = [0.0, 0.0], hi = [0.5, 0.5] }
n = [12, 12]
rho = 1.0
pressure = 1.0

[[regions]]
material = "light"
shape = { type = "box", lo = [0.5, 0.0], hi = [1.0, 0.5] }
n = [12, 12]
rho = 0.5
pressure = 1.0

[output]
png = false
render_field = "p"
"#;

#[test]
fn two_material_2d_panels_boundary_diagnostics_and_report_only() {
    let out = tmp("two-gas");
    std::fs::create_dir_all(&out).unwrap();
    let scene = out.join("two-gas.toml");
    std::fs::write(&scene, TWO_GAS).unwrap();
    let dir = out.join("cmp");
    let args = [
        scene.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--threads",
        "2",
        "--schedule",
        "sequential",
    ];
    let o = compare(&args);
    assert!(o.status.success(), "{}", text(&o));
    let r = report(&dir);
    check_runs(&dir, &r, 288);
    assert_eq!(r["schedule"], "sequential");
    assert_eq!(r["field"], "p");
    // Sequential: every run gets all the threads.
    for run in r["runs"].as_array().unwrap() {
        assert_eq!(run["threads"], 2);
        assert!(
            run["l1"].as_object().unwrap().is_empty(),
            "no exact solution"
        );
    }
    // Three panels of 400 px maps (compare::comparison_image_size), boundary in each.
    let (w, h, data) = png(&dir.join("p.png"));
    assert_eq!(w, 3 * 412 + 140);
    assert_eq!(h, 200 + 82);
    let red_in = |x0: u32, x1: u32| {
        (0..h)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let k = 3 * (y * w + x) as usize;
                data[k..k + 3] == [255, 0, 0]
            })
            .count()
    };
    for k in 0..3 {
        let x0 = 12 + k * 412;
        let n = red_in(x0, x0 + 400);
        // The x = 0.5 interface crosses the whole map height (200 px rows).
        assert!(n >= 180, "panel {k}: {n} boundary pixels");
    }
    // Diagnostics: write each run's diagnostics.csv (as the runner does), rebuild.
    for (k, f) in ["sph", "psph", "fsisph"].iter().enumerate() {
        let mut csv = String::from("t,mixing,kinetic energy\n");
        for i in 0..=20 {
            let t = i as f64 * 5e-4;
            csv.push_str(&format!("{t},{},{:e}\n", (k + 1) as f64 * t, 1e-3 * t * t));
        }
        std::fs::write(dir.join(f).join("diagnostics.csv"), csv).unwrap();
    }
    let mut again = args.to_vec();
    again.push("--report-only");
    let o = compare(&again);
    assert!(o.status.success(), "{}", text(&o));
    let r = report(&dir);
    for name in ["mixing", "kinetic energy"] {
        let file = r["diagnostic_images"][name].as_str().unwrap();
        let (w, h, _) = png(&dir.join(file));
        assert_eq!((w, h), (800, 500), "{name}");
    }
    assert!(dir.join("kinetic_energy.png").is_file());
    let fs = &r["runs"][2]["diagnostics"]["mixing"];
    assert_eq!(fs["final"]["t"].as_f64().unwrap(), 0.01);
    assert!((fs["final"]["value"].as_f64().unwrap() - 0.03).abs() < 1e-12);
    assert_eq!(fs["samples"].as_array().unwrap().len(), 8);
    assert!(r["notes"].as_array().unwrap().is_empty());
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("![mixing](mixing.png)"), "{md}");
    // A rebuild without `--schedule` keeps the schedule the runs were made with.
    let o = compare(&[
        scene.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--report-only",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(report(&dir)["schedule"], "sequential");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn unknown_formulation_problem_field_and_bad_set_exit_2_naming_them() {
    let sod = repo("scenes/sod.toml");
    let cases: [(Vec<&str>, &[&str]); 6] = [
        (
            vec![&sod, "--formulations", "sph,gadget"],
            &["unknown formulation `gadget`", "sph, psph, fsisph"],
        ),
        (
            vec!["--problem", "no-such-scene"],
            &["unknown problem `no-such-scene`", "sod"],
        ),
        (
            vec![&sod, "--field", "vorticity"],
            &["unknown field `vorticity`", "rho, p, u"],
        ),
        (vec![&sod, "--set", "regions.0.rho=oops"], &["--set"]),
        (
            vec!["/nonexistent/scene.toml"],
            &["/nonexistent/scene.toml", "cannot read"],
        ),
        (
            vec![&sod, "--schedule", "parallel"],
            &["unknown schedule `parallel`", "sequential, concurrent"],
        ),
    ];
    for (args, needles) in cases {
        let o = compare(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: `{n}` not in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn list_shows_the_shipped_scenes() {
    let o = compare(&["--list"]);
    assert!(o.status.success(), "{}", text(&o));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("sod ") && s.contains("sedov-2d"), "{s}");
}

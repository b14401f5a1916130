//! Smoke tests of the `fsisph` binary: a small Sod run, exit codes, `scenes`, `render`.

use std::path::PathBuf;
use std::process::{Command, Output};

fn fsisph(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fsisph"))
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
    let d = std::env::temp_dir().join(format!("fsisph-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn run_small_sod_then_render_its_final_state() {
    let out = tmp("sod");
    let o = fsisph(&[
        "run",
        &repo("scenes/sod.toml"),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "regions.0.n=[100]",
        "--set",
        "scene.end_time=0.05",
        "--threads",
        "2",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains(&format!("results in {}", out.display())),
        "{stdout}"
    );
    assert!(
        stdout.contains("particle-steps/s") && stdout.contains("energy error"),
        "{stdout}"
    );
    assert!(stdout.contains("vs exact: l1_p"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("final.csv")).unwrap();
    assert!(csv.starts_with("id,material,x,vx,mass,rho,u,P,cs,h\n"));
    assert!(out.join("summary.json").exists() && out.join("final_rho.png").exists());

    let png = out.join("p.png");
    let o = fsisph(&[
        "render",
        out.join("final.csv").to_str().unwrap(),
        "--field",
        "p",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let out = tmp("bad");
    let o = fsisph(&[
        "run",
        &repo("scenes/sod.toml"),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "regions.0.rho=-1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("sod.toml")
            && err.contains("`regions.0.rho` = -1 is outside the allowed range (0, inf)"),
        "{err}"
    );

    let o = fsisph(&[
        "run",
        &repo("scenes/sod.toml"),
        "--formulation",
        "fsisph",
        "--set",
        "fsisph.preset=\"nope\"",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("`fsisph.preset`"));

    let o = fsisph(&["resume", out.join("missing.bin").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let o = fsisph(&["run", "no-such-scene.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such-scene.toml: cannot read"));
}

#[test]
fn simulation_failure_exits_1_and_says_where_the_state_is() {
    let out = tmp("fail");
    let o = fsisph(&[
        "run",
        &repo("scenes/sod.toml"),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "regions.0.n=[50]",
        "--set",
        "integrator.dt_min=0.01",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("simulation failed") && err.contains("checkpoint.bin"),
        "{err}"
    );
    // The saved state can be drawn.
    let png = out.join("ck.png");
    let ck = out.join("checkpoint.bin");
    let o = fsisph(&[
        "render",
        ck.to_str().unwrap(),
        "--field",
        "rho",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn scenes_lists_the_shipped_scenes() {
    let o = fsisph(&["scenes"]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    for f in [
        "sod.toml",
        "noh-planar.toml",
        "sedov-2d.toml",
        "sedov-3d.toml",
    ] {
        assert!(s.contains(f), "{s}");
    }
    assert!(s.contains("Sod shock tube"), "{s}");
}

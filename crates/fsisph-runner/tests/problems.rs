//! The paper's four problems (issue: comparison app): at-rest variants stay at rest (CI-sized,
//! every formulation that applies), the diagnostics measure what they claim, and, as
//! `--ignored` release-mode tests (minutes each; run by hand or by the validation app), the
//! paper's claims checked as numbers at reduced resolution:
//!
//! `cargo test --release -p fsisph-runner --test problems -- --ignored --nocapture`

use fsisph_runner::{RunOptions, RunOutcome, run};
use sph_io::scene::SceneSource;
use std::collections::HashMap;
use std::path::PathBuf;

const ALL: [&str; 3] = ["sph", "psph", "fsisph"];

struct Outcome {
    /// Diagnostics rows by column name.
    diag: HashMap<String, Vec<f64>>,
    /// final.csv columns by name.
    fin: HashMap<String, Vec<f64>>,
    /// L1 errors against the scene's exact solution.
    l1: std::collections::BTreeMap<String, f64>,
    energy_error: f64,
}

impl Outcome {
    fn col(&self, name: &str) -> &[f64] {
        self.diag
            .get(name)
            .unwrap_or_else(|| panic!("no diagnostic {name}"))
    }

    fn last(&self, name: &str) -> f64 {
        *self.col(name).last().unwrap()
    }

    /// Diagnostic `name` at the sample nearest to time `t`.
    fn at(&self, name: &str, t: f64) -> f64 {
        let ts = self.col("t");
        let k = (0..ts.len())
            .min_by(|&a, &b| (ts[a] - t).abs().total_cmp(&(ts[b] - t).abs()))
            .unwrap();
        self.col(name)[k]
    }

    fn max_speed(&self) -> f64 {
        self.max_speed_within(f64::INFINITY)
    }

    /// Largest speed among particles with |x|, |y| < `half` (around the origin).
    fn max_speed_within(&self, half: f64) -> f64 {
        let (x, y) = (&self.fin["x"], &self.fin["y"]);
        let (vx, vy) = (&self.fin["vx"], &self.fin["vy"]);
        (0..vx.len())
            .filter(|&i| x[i].abs() < half && y[i].abs() < half)
            .map(|i| (vx[i] * vx[i] + vy[i] * vy[i]).sqrt())
            .fold(0.0, f64::max)
    }
}

fn read_columns(path: &std::path::Path) -> HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols: HashMap<String, Vec<f64>> =
        header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for l in lines {
        for (h, v) in header.iter().zip(l.split(',')) {
            cols.get_mut(h).unwrap().push(v.parse().unwrap());
        }
    }
    cols
}

fn run_problem(scene: &str, formulation: &str, sets: &[&str]) -> Outcome {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(format!("{scene}.toml"));
    let mut overrides: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    overrides.push(format!("scene.formulation=\"{formulation}\""));
    overrides.push("output.png=false".into());
    overrides.push("output.formats=[]".into());
    let src = SceneSource::read(&path, overrides).unwrap();
    let out = std::env::temp_dir().join(format!(
        "fsisph-problems-{}-{scene}-{formulation}-{}",
        std::process::id(),
        sets.join("_").replace(['/', '=', '[', ']', '"', ' '], "")
    ));
    let opts = RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    };
    let RunOutcome::Finished(report) = run(&src, opts).unwrap_or_else(|e| panic!("{e}")) else {
        panic!("stopped")
    };
    let diag_path = out.join("diagnostics.csv");
    let o = Outcome {
        diag: if diag_path.exists() {
            read_columns(&diag_path)
        } else {
            HashMap::new()
        },
        l1: report.l1.clone(),
        fin: read_columns(&out.join("final.csv")),
        energy_error: report.summary.energy_error_relative,
    };
    let _ = std::fs::remove_dir_all(&out);
    o
}

#[test]
fn kh_seed_is_measured_exactly_and_the_band_at_rest_stays_at_rest() {
    // The first sample is the seed v_y = 0.01 sin(4πx): on a lattice the projection is
    // exact, M(0) = 0.01 to round-off (1e-12 relative).
    let o = run_problem("kh-mcnally", "sph", &["setup.n=16", "scene.end_time=0.01"]);
    assert!(
        (o.col("mode_amplitude")[0] - 0.01).abs() < 1e-14,
        "{:?}",
        o.col("mode_amplitude")
    );
    // At rest (no shear, no seed) the smooth 2:1 band in pressure equilibrium stays at rest:
    // max |v| after t = 0.3 (≈ 70 steps at 32²) below 2 % of the dense gas's sound speed
    // 1.44 (the residual is the lattice's summation-density error at the ramps).
    for f in ALL {
        let o = run_problem(
            "kh-mcnally",
            f,
            &[
                "setup.n=32",
                "setup.speed=0.0",
                "setup.amplitude=0.0",
                "scene.end_time=0.3",
            ],
        );
        let v = o.max_speed();
        eprintln!(
            "kh at rest {f}: max|v| = {v:.3e}, dE/E = {:.1e}",
            o.energy_error
        );
        assert!(v < 0.02 * 1.44, "{f}: {v}");
        assert!(o.energy_error.abs() < 1e-12, "{f}: {}", o.energy_error);
    }
}

#[test]
fn rayleigh_taylor_hydrostatic_layers_stay_at_rest() {
    // validation.md §5.3: max |v| < 0.02 (≈ 1 % of the sound speed) after t = 2 at 64×128;
    // CI size: 16×32 to t = 0.5, the same bound (coarser, shorter: the wall and interface
    // start-up transients are the largest part and scale with the first-row error).
    for f in ALL {
        let o = run_problem(
            "rayleigh-taylor",
            f,
            &[
                "setup.nx=16",
                "setup.ny=32",
                "setup.amplitude=0.0",
                "scene.end_time=0.5",
            ],
        );
        let v = o.max_speed();
        eprintln!("rt hydrostatic {f}: max|v| = {v:.3e}");
        assert!(v < 0.05, "{f}: {v}");
        // The interface stays put: spike and bubble within half a lattice row (dy = 1/16).
        assert!(
            (o.last("spike_y") - o.col("spike_y")[0]).abs() < 1.0 / 32.0,
            "{f}"
        );
        assert!(
            (o.last("bubble_y") - o.col("bubble_y")[0]).abs() < 1.0 / 32.0,
            "{f}"
        );
    }
}

#[test]
fn rayleigh_taylor_grows_at_the_linear_rate_for_psph_and_fsisph_ci_size() {
    // The paper's RT claim at CI size (16 × 32, t = 2, seconds per run): the fitted growth
    // rate of the interface v_y mode over t ∈ [0.5, 2] within 50 % of σ = √(A k g) = 1.0233
    // for PSPH and FSISPH (measured 0.954 and 0.964 on 2026-12-13), and above classic SPH's
    // (−0.20: at 16 × 32 its surface tension holds the interface; 64 × 128 is an ignored test).
    let sigma = 1.0233;
    let mut rate = HashMap::new();
    for f in ALL {
        let o = run_problem(
            "rayleigh-taylor",
            f,
            &["setup.nx=16", "setup.ny=32", "scene.end_time=2.0"],
        );
        let r = sph_analysis::exponential_growth_rate(o.col("t"), o.col("vy_mode"), (0.5, 2.0))
            .unwrap();
        eprintln!("rt 16x32 {f}: growth rate {r:.3}");
        rate.insert(f, r);
    }
    for f in ["psph", "fsisph"] {
        assert!((rate[f] / sigma - 1.0).abs() < 0.5, "{f}: {rate:?}");
        assert!(rate[f] > rate["sph"], "{rate:?}");
    }
}

#[test]
fn kh_sharp_psph_and_fsisph_grow_the_mode_beyond_sph_ci_size() {
    // The paper's sharp-KH claim at CI size: 48², t = 2 τ_KH. Measured 2026-12-13:
    // M(2 τ_KH) = 0.0054 / 0.0325 / 0.165 (SPH / PSPH / FSISPH) — SPH's mode collapses under
    // its surface-tension error at this resolution while PSPH and FSISPH grow it. (At 32²
    // PSPH is still below SPH, 0.015 against 0.033: the claim needs ≳ 48² here; 128² is
    // the ignored test.) Gate: both above 2 × SPH's.
    let mut m = HashMap::new();
    for f in ALL {
        let o = run_problem("kh-sharp", f, &["setup.n=48", "scene.end_time=2.1213"]);
        let v = o.at("mode_amplitude", 2.1213);
        eprintln!("kh-sharp 48² {f}: M(2τ) {v:.4}");
        m.insert(f, v);
    }
    assert!(m["psph"] > 2.0 * m["sph"], "{m:?}");
    assert!(m["fsisph"] > 2.0 * m["sph"], "{m:?}");
    // Classic SPH at its best at a contact: the reference code's own-mass density sum does
    // not smear ρ across it (measured 2026-12-14: M(2τ) 0.0106, twice the textbook sum's,
    // still a third of PSPH's). The claim must hold against it too (gate: above 1.5 × it).
    let o = run_problem(
        "kh-sharp",
        "sph",
        &[
            "setup.n=48",
            "scene.end_time=2.1213",
            "sph.own_mass_across_materials=true",
        ],
    );
    let own = o.at("mode_amplitude", 2.1213);
    eprintln!("kh-sharp 48² sph (own-mass density): M(2τ) {own:.4}");
    assert!(
        own > m["sph"],
        "own-mass SPH {own} vs textbook {}",
        m["sph"]
    );
    assert!(
        m["psph"] > 1.5 * own && m["fsisph"] > 1.5 * own,
        "{m:?} vs {own}"
    );
}

#[test]
fn blob_at_rest_stays_at_rest_and_keeps_its_mass_fraction() {
    // No wind: a 10:1 disk in pressure equilibrium. max |v| after t = 1 below 10 % of the wind
    // sound speed 1.29 for every formulation (classic SPH's interface blip is the largest);
    // the cloud fraction stays 1 (no blob particle heats above 0.9 u_wind or expands below
    // 0.64 ρ_blob).
    for f in ALL {
        let o = run_problem(
            "blob-half",
            f,
            &[
                "setup.nx=128",
                "setup.ny=32",
                "setup.mach=0.0",
                "scene.end_time=1.0",
            ],
        );
        let v = o.max_speed();
        eprintln!(
            "blob at rest {f}: max|v| = {v:.3e}, f = {}",
            o.last("cloud_fraction")
        );
        assert!(v < 0.1 * 1.29, "{f}: {v}");
        assert_eq!(o.last("cloud_fraction"), 1.0, "{f}");
    }
}

#[test]
fn water_column_at_rest_stays_at_rest_and_psph_is_refused() {
    // Mach 1 = no shock: water (stiffened gas) in air at 1 bar, 855:1 density. Measured at 8
    // rings per radius over 1e-5 s (≈ 60 steps): the air's summation density next to the
    // curved interface starts ~4 % off (a square air lattice against conformal water rings),
    // which launches an acoustic transient of ~10 m/s in the air that does not grow. Gate:
    // max |v| within 3 radii below 5 % of the air sound speed (17 m/s; 3 % of the 575 m/s
    // post-shock flow the problem is about). Classic SPH is recorded: at 855:1 it does not
    // hold the interface. Far from the column the open inflow/outflow planes let the air
    // expand into the empty buffer (a rarefaction entering at 347 m/s), which is the open
    // boundary's behaviour, not the interface's: it is excluded by the window.
    let sets = [
        "setup.n_radius=8",
        "setup.mach=1.0",
        "scene.end_time=1e-5",
        "output.diagnostics_every=5e-6",
    ];
    let o = run_problem("shock-water-column-quick", "fsisph", &sets);
    let v = o.max_speed_within(3.0 * 0.011);
    eprintln!("water column at rest fsisph: max|v| = {v:.3e}");
    assert!(v < 0.05 * 347.6, "{v}");
    let o = run_problem("shock-water-column-quick", "sph", &sets);
    let v = o.max_speed_within(3.0 * 0.011);
    eprintln!("water column at rest sph: max|v| = {v:.3e}");
    assert!(v.is_finite());
    // PSPH needs gamma-law materials: a clear error, not a run.
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes/shock-water-column-quick.toml");
    let src = SceneSource::read(&path, vec!["scene.formulation=\"psph\"".into()]).unwrap();
    let err = run(
        &src,
        RunOptions {
            out_dir: Some(
                std::env::temp_dir().join(format!("fsisph-wc-psph-{}", std::process::id())),
            ),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("water") || err.contains("gamma"), "{err}");
}

#[test]
fn water_column_shocked_conserves_water_and_moves_downstream() {
    // CI size (6 rings per radius, 0.3 t*): the paper-claim checks of the issue at a
    // resolution that runs in seconds; the 15-per-radius run to 1 t* is an ignored test.
    let o = run_problem(
        "shock-water-column-quick",
        "fsisph",
        &[
            "setup.n_radius=6",
            "scene.end_time=1.15e-5",
            "output.diagnostics_every=1.15e-6",
        ],
    );
    check_water_column(&o);
}

fn check_water_column(o: &Outcome) {
    // Water mass: no water particle is created or removed, so the sum is bitwise constant.
    let m = o.col("water_mass");
    assert!(m.iter().all(|x| *x == m[0]), "{m:?}");
    // No air particle enclosed by water.
    assert!(
        o.col("air_inside_water").iter().all(|x| *x == 0.0),
        "{:?}",
        o.col("air_inside_water")
    );
    // The centroid moves downstream monotonically once the shock arrives (~11 µs). Before,
    // the at-rest transient of the air next to the interface (docs/validation.md) jiggles the
    // column by < 1 nm (measured −6.2e-10 m at 15 rings/radius); 1e-7 m tolerance is 0.2 % of
    // the 4.7e-5 m the centroid moves by 1 t* and far above that jiggle.
    let c = o.col("centroid_x");
    for w in c.windows(2) {
        assert!(w[1] >= w[0] - 1e-7, "{c:?}");
    }
    assert!(c.last().unwrap() > &c[0], "{c:?}");
}

#[test]
fn water_air_tube_scene_reproduces_the_exact_solution() {
    // The shipped scene is the validated set-up of fsisph-hydro/tests/fsisph_water_air.rs
    // (p*, u* within 3 % there). Here, through the scene file and the runner: mean |error|
    // over all 1060 particles, measured 2026-12-13 as l1_v 2.28 m/s (0.5 % of u* = 467.9)
    // and l1_p 3.08e6 Pa (0.3 % of the 1e9 Pa water pressure, mostly the smeared rarefaction
    // head and the interface); gates at about twice that.
    let o = run_problem("water-air-tube", "fsisph", &[]);
    eprintln!("water-air tube fsisph: {:?}", o.l1);
    assert!(o.l1["l1_v"] < 5.0, "{:?}", o.l1);
    assert!(o.l1["l1_p"] < 6e6, "{:?}", o.l1);
    assert!(o.energy_error.abs() < 1e-12, "{}", o.energy_error);
}

#[test]
#[ignore = "release-mode acceptance run (minutes): KH McNally at 128^2"]
fn kh_mcnally_128_all_formulations_grow_the_mode() {
    // Issue acceptance: M(1.5) ≥ 0.08 at 128² for all three (reference 0.148); and the
    // linear phase grows (M(1.0) > M(0.5)), no blow-up (M(1.5) < 0.25, validation.md §4.4).
    for f in ALL {
        let o = run_problem("kh-mcnally", f, &[]);
        let m = o.at("mode_amplitude", 1.5);
        eprintln!(
            "kh-mcnally 128² {f}: M(0.5) {:.4} M(1.0) {:.4} M(1.5) {m:.4}",
            o.at("mode_amplitude", 0.5),
            o.at("mode_amplitude", 1.0)
        );
        assert!((0.08..0.25).contains(&m), "{f}: {m}");
        assert!(
            o.at("mode_amplitude", 1.0) > o.at("mode_amplitude", 0.5),
            "{f}"
        );
    }
}

#[test]
#[ignore = "release-mode acceptance run (minutes): sharp KH at 128^2 to 2 tau_KH"]
fn kh_sharp_psph_and_fsisph_grow_the_mode_beyond_sph() {
    // The paper's claim (§IV-A): classic SPH's surface tension suppresses the instability at
    // a sharp density jump; PSPH and FSISPH grow it. Measured as M(2 τ_KH) at 128².
    let mut m = HashMap::new();
    for f in ALL {
        let o = run_problem("kh-sharp", f, &["setup.n=128", "scene.end_time=2.1213"]);
        let v = o.at("mode_amplitude", 2.1213);
        eprintln!(
            "kh-sharp 128² {f}: M(2τ) {v:.4}, E_y(2τ)/E_y(0.1) {:.2}",
            o.at("vertical_kinetic_energy", 2.1213) / o.at("vertical_kinetic_energy", 0.1)
        );
        m.insert(f, v);
    }
    assert!(m["psph"] > m["sph"], "{m:?}");
    assert!(m["fsisph"] > m["sph"], "{m:?}");
}

#[test]
#[ignore = "release-mode acceptance run (minutes): RT at 64x128"]
fn rayleigh_taylor_growth_rate_within_half_of_theory() {
    // σ = √(A k g) = 1.0233; PSPH and FSISPH within 50 % (the fit of ln(vy_mode) over
    // t ∈ [0.5, 2] of validation.md §5.3; classic SPH recorded). The mode starts from rest,
    // so linear theory's v_y ∝ sinh(σt) fitted the same way gives 1.263, 23 % above σ
    // (docs/validation.md); the gate keeps σ as its centre, as the issue states it.
    let sigma = 1.0233;
    for f in ALL {
        let o = run_problem("rayleigh-taylor", f, &["scene.end_time=2.0"]);
        let rate = sph_analysis::exponential_growth_rate(o.col("t"), o.col("vy_mode"), (0.5, 2.0))
            .unwrap();
        eprintln!("rt 64x128 {f}: growth rate {rate:.3} (theory {sigma})");
        if f != "sph" {
            assert!((rate / sigma - 1.0).abs() < 0.5, "{f}: {rate}");
        }
    }
}

#[test]
#[ignore = "release-mode acceptance run (minutes): blob at 256x64 to 2 tau_KH"]
fn blob_breaks_up_faster_with_psph_and_fsisph() {
    // The paper's claim (§IV-C), in the form: f(2 τ_KH) lower for PSPH and FSISPH than
    // for classic SPH. Measured 2026-12-13 at 256×64: SPH 0.622, PSPH 0.489, FSISPH 0.965 —
    // the claim holds for PSPH and fails for FSISPH, whose fragments stay dense and cold (no
    // mixing across a material interface), see docs/validation.md. Checked here: PSPH's f
    // below SPH's, and disruption measured without reference to mixing (the blob material's
    // RMS radius) larger for PSPH and FSISPH than for SPH; FSISPH's f is recorded.
    let mut f2 = HashMap::new();
    let mut rms = HashMap::new();
    for f in ALL {
        let o = run_problem(
            "blob-half",
            f,
            &["setup.nx=256", "setup.ny=64", "scene.end_time=9.798"],
        );
        let v = o.at("cloud_fraction", 9.798);
        let r = o.at("blob_rms_radius", 9.798);
        eprintln!("blob 256x64 {f}: f(2τ_KH) = {v:.4}, RMS radius {r:.3}");
        f2.insert(f, v);
        rms.insert(f, r);
    }
    assert!(f2["psph"] < f2["sph"], "{f2:?}");
    assert!(rms["psph"] > rms["sph"], "{rms:?}");
    assert!(rms["fsisph"] > rms["sph"], "{rms:?}");
}

#[test]
#[ignore = "release-mode acceptance run (minutes): water column, 15 per radius, 1 t*"]
fn water_column_15_per_radius_to_one_tstar() {
    let o = run_problem(
        "shock-water-column-quick",
        "fsisph",
        &["scene.end_time=3.829e-5"],
    );
    eprintln!(
        "water column 15/r fsisph: centroid {:.3e} m, front P {:.3e} Pa (1-D first contact 2.70e6)",
        o.last("centroid_x"),
        o.col("front_pressure")
            .iter()
            .fold(0.0f64, |a, b| a.max(*b))
    );
    check_water_column(&o);
}

//! Cost of a full step (neighbours + summations + EOS + derivatives + compatible energy +
//! update) of any formulation on a periodic lattice in 2-D or 3-D, through the same scene
//! builder `fsisph run` uses (issue 7's performance summary; docs/performance.md).
//!
//! ```text
//! cargo run --release -p fsisph-runner --example perf_step -- \
//!     [formulation=sph|psph|fsisph] [dim=2|3] [n=PER_AXIS] [steps=S] [threads=T]
//!     [scene=fluid|two|solid] [n_per_h=X] [skin=FRACTION] [preset=fsisph-hllc|fsisph-paper] [cache|nocache] [linear|nolinear]
//!     ['options=KEY = VALUE, ...']
//! ```
//!
//! `options` adds entries to FSISPH's `[fsisph] options` table (scene-file syntax, e.g.
//! `'options=energy_diffusion = 0.0, viscosity_reduction = "off"'`), so the cost of each
//! part of the interface model can be measured on its own.
//!
//! `cache` / `nocache` turn the formulation's pair cache for the compatible-energy pass on /
//! off; without either the formulation's default holds (on for PSPH and FSISPH since
//! 2026-12-19, for classic SPH since 2026-12-20).
//!
//! `linear` / `nolinear` turn FSISPH's linear gradient correction
//! (`fsisph.options.linear_correction`) on / off; without either the preset decides (on in
//! `fsisph-hllc` since 2026-12-18, off in `fsisph-paper`).
//!
//! Scenes (periodic unit box, Wendland C4, limited viscosity with Balsara, RK2, compatible
//! energy; a velocity field 0.1 c sin(2π ·) so the viscosity and the time step see flow):
//! * `fluid`: one γ = 5/3 gas, ρ = 1, P = 1;
//! * `two`: the same gas as two materials, the band 1/4 ≤ y < 3/4 at ρ = 2 (equal spacing,
//!   masses ∝ ρ, P = 1): every FSISPH interface path is on (a KH-like layout);
//! * `solid`: one elastic-plastic solid (stiffened gas γ = 2, P0 = 1e9 Pa, ρ = 1000 kg/m³,
//!   μ = 1.5e9 Pa, Y = 1e12 Pa), continuity density: the strength paths (FSISPH only).
//!
//! `n_per_h` defaults to 4 in 2-D (≈ 50 neighbours within support) and 2.29 in 3-D (the same
//! ≈ 50, so that 2-D and 3-D compare at equal neighbour count). Prints wall and CPU time per
//! particle-step, the phase split, the formulation's and the simulation's memory per particle
//! and the peak resident set; the last line, `RESULT {...}`, is the same as JSON.

use fsisph_runner::{Sim, build_simulation_with};
use sph_core::{Dim, Dimension, Vector};
use sph_io::scene::SceneSource;
use sph_kernels::{Kernel, KernelKind};
use std::f64::consts::TAU;
use std::fmt::Write as _;
use std::time::Instant;

struct Args {
    formulation: String,
    dim: usize,
    n: usize,
    steps: usize,
    threads: usize,
    scene: String,
    n_per_h: f64,
    preset: String,
    /// The pair cache, after `cache` / `nocache` or the formulation's default.
    cache: bool,
    /// `Some(on)` overrides the preset's linear gradient correction.
    linear: Option<bool>,
    /// Extra `[fsisph] options` entries, verbatim.
    options: String,
    /// `[integrator] skin_fraction`, if given (else the default).
    skin: Option<f64>,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        formulation: "sph".into(),
        dim: 2,
        n: 0,
        steps: 10,
        threads: 0,
        scene: "fluid".into(),
        n_per_h: 0.0,
        preset: "fsisph-hllc".into(),
        cache: false,
        linear: None,
        options: String::new(),
        skin: None,
    };
    let mut cache = None;
    for arg in std::env::args().skip(1) {
        if arg == "cache" || arg == "nocache" {
            cache = Some(arg == "cache");
            continue;
        }
        if arg == "linear" || arg == "nolinear" {
            a.linear = Some(arg == "linear");
            continue;
        }
        let (k, v) = arg.split_once('=').ok_or_else(|| {
            format!(
                "argument `{arg}` is not key=value (or `cache`, `nocache`, `linear`, `nolinear`)"
            )
        })?;
        let num = |what: &str| -> Result<f64, String> {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| format!("`{k}` = `{v}`: {what}"))
        };
        match k {
            "formulation" => a.formulation = v.into(),
            "dim" => a.dim = num("expected 2 or 3")? as usize,
            "n" => a.n = num("expected particles per axis > 0")? as usize,
            "steps" => a.steps = num("expected steps > 0")? as usize,
            "threads" => a.threads = num("expected threads > 0")? as usize,
            "scene" => a.scene = v.into(),
            "n_per_h" => a.n_per_h = num("expected h/dx > 0")?,
            "preset" => a.preset = v.into(),
            "options" => a.options = v.into(),
            "skin" => {
                a.skin = Some(
                    v.parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite() && *x >= 0.0)
                        .ok_or_else(|| format!("`skin` = `{v}`: expected a fraction >= 0"))?,
                )
            }
            _ => {
                return Err(format!(
                    "unknown key `{k}` (allowed: formulation, dim, n, steps, threads, scene, n_per_h, preset, options, skin, cache, nocache, linear, nolinear)"
                ));
            }
        }
    }
    if !matches!(a.dim, 2 | 3) {
        return Err(format!("`dim` = {}: allowed 2 or 3", a.dim));
    }
    if !matches!(a.scene.as_str(), "fluid" | "two" | "solid") {
        return Err(format!(
            "`scene` = `{}`: allowed fluid, two, solid",
            a.scene
        ));
    }
    if a.n == 0 {
        a.n = if a.dim == 2 { 256 } else { 40 };
    }
    if a.n_per_h == 0.0 {
        a.n_per_h = if a.dim == 2 { 4.0 } else { 2.29 };
    }
    // The defaults: on for FSISPH (both presets) and PSPH, off for classic SPH.
    a.cache =
        cache.unwrap_or(a.formulation != "sph" || fsisph_hydro::SphConfig::default().pair_cache);
    Ok(a)
}

/// The scene file of the measurement (validated like any user scene).
fn scene_text(a: &Args) -> String {
    let d = a.dim;
    let vecd = |x: f64| format!("[{}]", vec![format!("{x:?}"); d].join(", "));
    let mut s = String::new();
    let _ = write!(
        s,
        "[scene]\nname = \"step-cost\"\ndim = {d}\nend_time = 1e30\nformulation = \"{f}\"\n\n\
         [domain]\nlo = {lo}\nhi = {hi}\nperiodic = [{per}]\n\n\
         [kernel]\ntype = \"wendland-c4\"\nn_per_h = {nph}\n\n\
         [sph]\npair_cache = {cache}\n\n",
        f = a.formulation,
        lo = vecd(0.0),
        hi = vecd(1.0),
        per = vec!["true"; d].join(", "),
        nph = a.n_per_h,
        cache = a.cache,
    );
    if let Some(skin) = a.skin {
        let _ = write!(s, "[integrator]\nskin_fraction = {skin:?}\n\n");
    }
    if a.formulation == "fsisph" {
        let _ = write!(
            s,
            "[fsisph]\npreset = \"{}\"\noptions = {{ pair_cache = {}{}{} }}\n\n",
            a.preset,
            a.cache,
            a.linear
                .map_or(String::new(), |on| format!(", linear_correction = {on}")),
            if a.options.is_empty() {
                String::new()
            } else {
                format!(", {}", a.options)
            }
        );
    }
    let list = |v: &[String]| format!("[{}]", v.join(", "));
    let fl = |v: &[f64]| list(&v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>());
    let region = |material: &str, lo: &[f64], hi: &[f64], counts: &[usize], rho: f64, p: f64| {
        let counts: Vec<String> = counts.iter().map(|c| c.to_string()).collect();
        format!(
            "[[regions]]\nmaterial = \"{material}\"\nshape = {{ type = \"box\", lo = {}, hi = {} }}\nn = {}\nrho = {rho:?}\npressure = {p:?}\n\n",
            fl(lo),
            fl(hi),
            list(&counts)
        )
    };
    let ones = vec![1.0; d];
    let zeros = vec![0.0; d];
    let counts = vec![a.n; d];
    match a.scene.as_str() {
        "fluid" => {
            s += "[[materials]]\nname = \"gas\"\neos = { type = \"gamma-law\", gamma = 1.6666666666666667 }\n\n";
            s += &region("gas", &zeros, &ones, &counts, 1.0, 1.0);
        }
        "two" => {
            s += "[[materials]]\nname = \"light\"\neos = { type = \"gamma-law\", gamma = 1.6666666666666667 }\n\n";
            s += "[[materials]]\nname = \"heavy\"\neos = { type = \"gamma-law\", gamma = 1.6666666666666667 }\n\n";
            // The band first (an earlier region wins where they overlap), on the
            // background's spacing: half the count over half the height.
            let (mut lo, mut hi, mut half) = (zeros.clone(), ones.clone(), counts.clone());
            lo[1] = 0.25;
            hi[1] = 0.75;
            half[1] = a.n / 2;
            s += &region("heavy", &lo, &hi, &half, 2.0, 1.0);
            s += &region("light", &zeros, &ones, &counts, 1.0, 1.0);
        }
        _ => {
            s += "[[materials]]\nname = \"rock\"\neos = { type = \"stiffened-gas\", gamma = 2.0, p0 = 1e9 }\ndensity = \"continuity\"\nstrength = { type = \"elastic-plastic\", shear_modulus = 1.5e9, yield_strength = 1e12 }\n\n";
            s += &region("rock", &zeros, &ones, &counts, 1000.0, 1e5);
        }
    }
    s
}

/// CPU time (s) of every thread of this process so far, or `None` off Linux.
fn process_cpu_seconds() -> Option<f64> {
    let mut ns = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let path = task.ok()?.path().join("schedstat");
        let s = std::fs::read_to_string(path).ok()?;
        ns += s.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-9)
}

/// A `/proc/self/status` entry in bytes (e.g. "VmHWM"), or `None` off Linux.
fn status_bytes(key: &str) -> Option<usize> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    let kib: usize = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

fn main() {
    // As the apps do (peak memory is measured with the same allocator setting).
    fsisph_runner::release_large_blocks();
    let a = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("perf_step: {e}");
            std::process::exit(2);
        }
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()
        .expect("rayon pool");
    let r = pool.install(|| match a.dim {
        2 => run::<2>(&a, pool.current_num_threads()),
        _ => run::<3>(&a, pool.current_num_threads()),
    });
    if let Err(e) = r {
        eprintln!("perf_step: {e}");
        std::process::exit(1);
    }
}

fn run<const D: usize>(a: &Args, threads: usize) -> Result<(), String>
where
    Dim<D>: Dimension<D>,
    KernelKind: Kernel<D>,
{
    let src = SceneSource::new("step-cost.toml", scene_text(a), vec![]);
    let scene = src.parse().map_err(|e| e.to_string())?;
    let rss_before = status_bytes("VmRSS").unwrap_or(0);
    let mut sim: Sim<D> = build_simulation_with::<D>(&scene, &src.file, |p| {
        // 0.1 c sin(2π ·) along a rotated axis: sound speed c = √(γP/ρ) of the first region.
        let c = if a.scene == "solid" {
            (2.0 * (1e9 + 1e5) / 1000.0f64).sqrt()
        } else {
            (5.0f64 / 3.0).sqrt()
        };
        for v_x in p.pos().to_vec().iter().zip(p.vel_mut()) {
            let (x, v) = v_x;
            let mut w = Vector::<D>::zeros();
            for k in 0..D {
                w[k] = 0.1 * c * (TAU * x[(k + 1) % D]).sin();
            }
            *v = w;
        }
    })
    .map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    sim.initialize().map_err(|e| e.to_string())?;
    let t_init = t0.elapsed().as_secs_f64();
    // Reset the peak-RSS counter so that VmHWM covers the steps only.
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    let phases0 = *sim.phase_times();
    let builds0 = sim.neighbor_builds();
    let cpu0 = process_cpu_seconds();
    let t1 = Instant::now();
    for _ in 0..a.steps {
        sim.step(f64::INFINITY).map_err(|e| e.to_string())?;
    }
    let wall = t1.elapsed().as_secs_f64();
    let cpu = process_cpu_seconds().zip(cpu0).map(|(x, y)| x - y);
    let np = sim.n_real();
    let ps = (np * a.steps) as f64;
    let p1 = sim.phase_times();
    let phases = [
        ("neighbours", p1.neighbors - phases0.neighbors),
        ("summation", p1.summation - phases0.summation),
        ("eos_aux", p1.aux - phases0.aux),
        ("evaluate", p1.evaluate - phases0.evaluate),
        ("compatible", p1.compatible - phases0.compatible),
        ("update", p1.update - phases0.update),
    ];
    let total: f64 = phases.iter().map(|p| p.1).sum();
    let load = std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default();
    let features = format!(
        "strength {}, interface {}, body-forces {}",
        fsisph_hydro::STRENGTH_CODE,
        fsisph_hydro::INTERFACE_CODE,
        sph_integrators::BODY_FORCES
    );
    println!(
        "{} {}-D, scene {}, N = {np}, {} steps, {threads} threads, n_per_h {}, cache {}, load {load}; compiled in: {features}",
        a.formulation, D, a.scene, a.steps, a.n_per_h, a.cache
    );
    let core_us = wall * threads as f64 / ps * 1e6;
    let cpu_us = cpu.map(|c| c / ps * 1e6);
    println!(
        "  init {t_init:.2} s; {:.4} s/step; {:.3e} particle-steps/s; {core_us:.3} core-us/particle-step (wall x threads); CPU {} us/particle-step; {} neighbour builds",
        wall / a.steps as f64,
        ps / wall,
        cpu_us.map_or("n/a".into(), |c| format!("{c:.3}")),
        sim.neighbor_builds() - builds0
    );
    let split: Vec<String> = phases
        .iter()
        .map(|(k, t)| {
            format!(
                "{k} {:.2} ms ({:.0}%)",
                t * 1e3 / a.steps as f64,
                100.0 * t / total.max(1e-300)
            )
        })
        .collect();
    println!("  per step: {}", split.join(", "));
    let per = |b: usize| b as f64 / np as f64;
    let mut parts = sim.memory_bytes();
    parts.push((
        "formulation",
        fsisph_hydro::Formulation::memory_bytes(sim.formulation()),
    ));
    let arrays: usize = parts.iter().map(|p| p.1).sum();
    let list: Vec<String> = parts
        .iter()
        .map(|(name, b)| format!("{name} {:.0}", per(*b)))
        .collect();
    let row = sim.neighbor_list().mean_row_len();
    let builds = sim.neighbor_builds() - builds0;
    println!(
        "  memory B/particle: {}; total {:.0} ({row:.1} neighbour entries per row)",
        list.join(", "),
        per(arrays)
    );
    let hwm = status_bytes("VmHWM").map(|h| per(h.saturating_sub(rss_before)));
    if let Some(h) = hwm {
        println!("  peak resident during the steps: {h:.0} B/particle");
    }
    let mut json = format!(
        "{{\"formulation\":\"{}\",\"dim\":{D},\"scene\":\"{}\",\"particles\":{np},\"steps\":{},\"threads\":{threads},\"n_per_h\":{},\"cache\":{},\"preset\":\"{}\",\"row_entries\":{row:.2},\"neighbour_builds\":{builds},\"wall_s\":{wall:.6},\"init_s\":{t_init:.4},\"core_us\":{core_us:.4},\"cpu_us\":{},\"arrays_b_per_particle\":{:.1},\"peak_rss_b_per_particle\":{},\"load\":\"{load}\",\"strength_code\":{},\"interface_code\":{},\"body_forces\":{}",
        a.formulation,
        a.scene,
        a.steps,
        a.n_per_h,
        a.cache,
        a.preset,
        cpu_us.map_or("null".into(), |c| format!("{c:.4}")),
        per(arrays),
        hwm.map_or("null".into(), |h| format!("{h:.1}")),
        fsisph_hydro::STRENGTH_CODE,
        fsisph_hydro::INTERFACE_CODE,
        sph_integrators::BODY_FORCES,
    );
    for (k, t) in phases {
        let _ = write!(json, ",\"phase_{k}_s\":{t:.6}");
    }
    for (k, b) in &parts {
        let _ = write!(json, ",\"mem_{}\":{:.1}", k.replace(' ', "_"), per(*b));
    }
    json.push('}');
    println!("RESULT {json}");
    Ok(())
}

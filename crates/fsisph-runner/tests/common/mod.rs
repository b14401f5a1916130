//! Scenes and helpers shared by the runner's integration tests.

use fsisph_runner::{RunError, RunOptions, RunOutcome, run};
use sph_io::scene::SceneSource;
use std::path::{Path, PathBuf};

/// Run `src` on one thread into a fresh temporary directory named after `tag`, give
/// `inspect` the directory (the run's files are still there), then remove it.
#[allow(dead_code)]
pub fn run_in_temp<T>(
    src: &SceneSource,
    tag: &str,
    inspect: impl FnOnce(&Result<RunOutcome, RunError>, &Path) -> T,
) -> T {
    let out: PathBuf =
        std::env::temp_dir().join(format!("fsisph-runner-{tag}-{}", std::process::id()));
    let r = run(
        src,
        RunOptions {
            out_dir: Some(out.clone()),
            threads: Some(1),
            ..Default::default()
        },
    );
    let v = inspect(&r, &out);
    let _ = std::fs::remove_dir_all(&out);
    v
}

/// Density of the elastic bar (kg/m³).
#[allow(dead_code)]
pub const RHO: f64 = 1000.0;
/// Amplitude of its square-wave velocity (m/s).
#[allow(dead_code)]
pub const A: f64 = 0.1;

/// A periodic 1-D bar of stiffened-gas "rock" (γ = 2, P0 = 1e9 Pa, ρ = [`RHO`], 200
/// particles, continuity density) with velocity +[`A`] on [0, ½) and −[`A`] on [½, 1); the
/// `strength` line (e.g. `strength = { type = "none" }`) goes into its material.
#[allow(dead_code)]
pub fn elastic_bar(strength: &str, formulation: &str, end_time: f64) -> String {
    format!(
        r#"
[scene]
name = "elastic-bar"
dim = 1
end_time = {end_time:e}
formulation = "{formulation}"

[domain]
lo = [0.0]
hi = [1.0]
periodic = [true]

[kernel]
type = "wendland-c4"
n_per_h = 4.0

[[materials]]
name = "rock"
eos = {{ type = "stiffened-gas", gamma = 2.0, p0 = 1e9 }}
density = "continuity"
{strength}

[[regions]]
material = "rock"
shape = {{ type = "box", lo = [0.0], hi = [0.5] }}
n = [100]
rho = {RHO}
pressure = 1e5
velocity = [{A}]

[[regions]]
material = "rock"
shape = {{ type = "box", lo = [0.5], hi = [1.0] }}
n = [100]
rho = {RHO}
pressure = 1e5
velocity = [-{A}]
"#
    )
}

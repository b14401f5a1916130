//! # fsisph-runner
//!
//! Turns a scene file (see `sph_io::scene` and docs/scenes.md) into a running simulation and
//! its results. Used by the `fsisph` command-line program and by the comparison app.
//!
//! * [`build_simulation`]: scene → particles (lattices of `sph-problems`, mass matching,
//!   energy sources), materials (`EosRegistry::with_builtins`), domain, walls, gravity,
//!   kernel, viscosity and formulation ([`build_formulation`], the one place a formulation is
//!   chosen by name), in the dimension the scene names.
//! * [`run`]: initialise, step to the end time writing snapshots at the requested times,
//!   then `final.csv`, `summary.json` and a PNG of the chosen field (a profile against the
//!   exact solution in 1-D), inside a rayon pool of the requested size. A stop flag (Ctrl-C)
//!   writes `checkpoint.bin` and returns; a simulation error writes the last good state
//!   and the diagnostic, then returns the error.
//! * [`resume`]: continue from `checkpoint.bin` (which carries the scene text and the
//!   overrides); the final state is bitwise identical to an uninterrupted run.
//!
//! Output contract (docs/cli.md): `DIR/final.csv` with the header
//! `id,material,x[,y,z],vx[,vy,vz],mass,rho,u,P,cs,h`; `DIR/summary.json` with at least
//! `steps`, `end_time`, `wall_seconds`, `particles`, `particle_steps_per_second`,
//! `energy_error_relative` ((E_end − E_0)/|E_0|) and `momentum_error`
//! (|P_end − P_0| / max(Σm|v|₀, Σm|v|_end), or / Σ m c₀ for a gas that starts and ends at
//! rest); `DIR/snapshots/` (VTU + `snapshot.pvd`, CSV on request); `DIR/final_<field>.png`;
//! `DIR/checkpoint.bin`.
//!
//! ```
//! use fsisph_runner::{RunOptions, RunOutcome, run};
//! use sph_io::scene::SceneSource;
//! let text = r#"
//! [scene]
//! name = "doc-tube"
//! dim = 1
//! end_time = 0.02
//! [[materials]]
//! name = "gas"
//! eos = { type = "gamma-law", gamma = 1.4 }
//! [[regions]]
//! material = "gas"
//! shape = { type = "box", lo = [0.0], hi = [1.0] }
//! n = [50]
//! rho = 1.0
//! pressure = 1.0
//! [[boundaries]]
//! type = "reflecting-wall"
//! axis = 0
//! position = 0.0
//! side = "lower"
//! [[boundaries]]
//! type = "reflecting-wall"
//! axis = 0
//! position = 1.0
//! side = "upper"
//! [output]
//! png = false
//! "#;
//! let out = std::env::temp_dir().join(format!("fsisph-runner-doc-{}", std::process::id()));
//! let opts = RunOptions { out_dir: Some(out.clone()), threads: Some(1), ..Default::default() };
//! let RunOutcome::Finished(report) = run(&SceneSource::new("doc.toml", text, vec![]), opts).unwrap()
//! else { panic!("not stopped") };
//! // A gas at rest between walls stays at rest and keeps its energy.
//! assert!(report.summary.energy_error_relative.abs() < 1e-12);
//! assert!(std::fs::read_to_string(out.join("final.csv")).unwrap()
//!     .starts_with("id,material,x,vx,mass,rho,u,P,cs,h\n"));
//! std::fs::remove_dir_all(&out).unwrap();
//! ```

// Denied, not forbidden: one call into the C library (`alloc`, with its safety argument).
#![deny(unsafe_code)]
#![deny(missing_docs)]

#[allow(unsafe_code)]
mod alloc;
mod build;
mod diagnostics;
mod error;
mod exact;
mod formulation;
mod output;
mod progress;
mod run;
mod scenes;
mod setup;

pub use alloc::release_large_blocks;
pub use build::{
    Sim, build_domain, build_materials, build_particles, build_simulation, build_simulation_with,
    integrator_config, scene_domain,
};
pub use diagnostics::{ProblemDiagnostics, write_diagnostics_csv};
pub use error::RunError;
pub use exact::{Computed, Exact, ExactState, curve, l1_errors};
pub use formulation::{DynFormulation, build_formulation, viscosity};
pub use output::{
    DomainBox, StateColumns, read_state_csv, read_state_vtu, render_state, snapshot_time,
    write_state_csv, write_vtu_snapshot,
};
pub use progress::{log_lines, progress_line};
pub use run::{
    AnyCheckpoint, Bookkeeping, Progress, ProgressFn, RunCheckpoint, RunMinima, RunOptions,
    RunOutcome, RunReport, default_out_dir, render_file, resume, run,
};
pub use scenes::{SceneEntry, find_scene_dir, list_scenes};
pub use setup::{ResolvedSetup, resolve_setup};

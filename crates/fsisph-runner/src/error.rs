//! The runner's error type.

use sph_io::IoError;
use sph_io::scene::SceneError;
use std::path::PathBuf;
use thiserror::Error;

/// Errors of building or running a scene. [`RunError::is_input_error`] separates bad input
/// (exit code 2 in the CLI) from failures of the simulation or of the output (exit code 1).
#[derive(Debug, Error)]
pub enum RunError {
    /// The scene file is malformed or invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The scene is valid but cannot be built (an empty region, an EOS that rejects its
    /// parameters, an unavailable formulation, ...); names the key.
    #[error("{file}: `{key}`: {message}")]
    Setup {
        /// Scene file.
        file: String,
        /// Dotted key path.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A checkpoint or snapshot file cannot be used.
    #[error("{}: {message}", .path.display())]
    BadFile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The simulation failed; the last good state was checkpointed.
    #[error("simulation failed: {message} (last good state at t = {time} saved to {}; diagnostic in {})", .checkpoint.display(), .diagnostic.display())]
    Simulation {
        /// The driver's diagnostic.
        message: String,
        /// Time of the saved state.
        time: f64,
        /// The checkpoint of the last good state.
        checkpoint: PathBuf,
        /// The diagnostic file.
        diagnostic: PathBuf,
    },
    /// An output directory or file could not be created.
    #[error("{}: {message}", .path.display())]
    Output {
        /// The path.
        path: PathBuf,
        /// The OS error.
        message: String,
    },
    /// Writing output failed.
    #[error("output: {0}")]
    Io(#[from] IoError),
    /// The thread pool could not be built.
    #[error("thread pool: {0}")]
    Threads(String),
}

impl RunError {
    /// True for errors caused by the input (scene, overrides, files given), false for
    /// failures while running or writing.
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            RunError::Scene(_) | RunError::Setup { .. } | RunError::BadFile { .. }
        )
    }
}

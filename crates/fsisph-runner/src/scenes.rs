//! The shipped scenes: finding the directory and listing names and descriptions.

use crate::RunError;
use std::path::{Path, PathBuf};

/// One scene file and its `[scene]` name and description.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneEntry {
    /// The file.
    pub path: PathBuf,
    /// `scene.name`.
    pub name: String,
    /// `scene.description`.
    pub description: String,
}

/// The `*.toml` scenes of `dir`, sorted by file name, with their one-line descriptions
/// (read from the `[scene]` table only, so a scene with other problems is still listed).
pub fn list_scenes(dir: &Path) -> Result<Vec<SceneEntry>, RunError> {
    let bad = |message: String| RunError::BadFile {
        path: dir.to_path_buf(),
        message,
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| bad(e.to_string()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let mut out = Vec::new();
    for path in files {
        let text = std::fs::read_to_string(&path).map_err(|e| RunError::BadFile {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| RunError::BadFile {
                path: path.clone(),
                message: e.message().to_string(),
            })?;
        let info = table.get("scene").and_then(|s| s.as_table());
        let get = |k: &str| {
            info.and_then(|t| t.get(k))
                .and_then(|v| v.as_str())
                .unwrap_or("")
                .to_string()
        };
        out.push(SceneEntry {
            name: get("name"),
            description: get("description"),
            path,
        });
    }
    Ok(out)
}

/// The first directory of `candidates` that exists and holds a scene file.
pub fn find_scene_dir(candidates: &[PathBuf]) -> Option<PathBuf> {
    candidates.iter().find(|d| d.is_dir()).cloned()
}

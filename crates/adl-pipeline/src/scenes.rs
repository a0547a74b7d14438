//! Loading the block-insertion scenes (`scenes/*.toml`) from a directory.

use std::path::Path;

use anyhow::{Context, Result, bail};

use crate::fsutil::read_to_string;

/// Load every `*.toml` file of `dir` as an [`adl_sim::Scene`] named after its file stem, sorted
/// by name. Errors name the file; a directory without scenes is an error.
pub fn load_scenes(dir: &Path) -> Result<Vec<adl_sim::Scene>> {
    let entries = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read scene directory {}", dir.display()))?;
    let mut paths = Vec::new();
    for entry in entries {
        let entry =
            entry.with_context(|| format!("cannot read scene directory {}", dir.display()))?;
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "toml") && path.is_file() {
            paths.push(path);
        }
    }
    paths.sort();
    let mut scenes = Vec::new();
    for path in paths {
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default()
            .to_string();
        let text = read_to_string(&path)?;
        let scene = adl_sim::Scene::from_toml_str(&name, &text)
            .with_context(|| format!("in {}", path.display()))?;
        scenes.push(scene);
    }
    if scenes.is_empty() {
        bail!("no scene files (*.toml) in {}", dir.display());
    }
    scenes.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(scenes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loads_sorted_and_names_the_bad_file() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("b.toml"), "").unwrap();
        std::fs::write(dir.path().join("a.toml"), "board_size = 0.3").unwrap();
        std::fs::write(dir.path().join("notes.txt"), "x").unwrap();
        let s = load_scenes(dir.path()).unwrap();
        assert_eq!(
            s.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(),
            ["a", "b"]
        );
        std::fs::write(dir.path().join("c.toml"), "walls = 1").unwrap();
        let e = format!("{:#}", load_scenes(dir.path()).unwrap_err());
        assert!(e.contains("c.toml") && e.contains("malformed TOML"), "{e}");
        let empty = tempfile::tempdir().unwrap();
        assert!(
            load_scenes(empty.path())
                .unwrap_err()
                .to_string()
                .contains("no scene files")
        );
    }
}

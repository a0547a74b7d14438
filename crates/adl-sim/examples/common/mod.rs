//! What the adl-sim examples share: the committed block-insertion scenes, read from `scenes/`.
//! (The commands load scenes with `adl_commands::scenes::load_scenes`; adl-sim itself does no
//! file IO and may not depend on adl-commands, so the examples keep this small reader.)

use adl_sim::Scene;

/// Every `scenes/*.toml` of the working directory (the workspace root), sorted by file name,
/// each named after its file stem.
pub fn workspace_scenes() -> Result<Vec<Scene>, String> {
    let mut paths: Vec<_> = std::fs::read_dir("scenes")
        .map_err(|e| format!("cannot read scenes/ (run from the workspace root): {e}"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let name = p.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            Scene::from_toml_str(name, &text).map_err(|e| e.to_string())
        })
        .collect()
}

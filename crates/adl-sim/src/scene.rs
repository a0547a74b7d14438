//! Scenes: a 20 cm x 20 cm board with walls, parsed from TOML. A task's slot may sit anywhere
//! on the board where it fits ([`Scene::slot_fits`]); the scene fixes only the walls.
//!
//! Coordinates (SI, metres): rapier's `y` axis points up; the board top surface is the plane
//! `y = 0`; the board spans `x, z` in `[-size/2, size/2]`.

use parry3d::math::{Pose, Vector};
use parry3d::query::{Ray, RayCast};
use parry3d::shape::Cuboid;
use serde::{Deserialize, Serialize};

/// Errors when parsing or validating a scene file: the TOML error every domain's file shares
/// (kind `scene`); messages name the scene and the field.
pub type SceneError = adl_text::TomlError;

/// The on-disk scene description (`scenes/*.toml`). Unknown fields are rejected.
///
/// ```toml
/// description = "two walls"
/// board_size = 0.2        # m, side of the square board (default 0.2)
/// [[walls]]
/// center = [0.0, -0.075]  # m, (x, z) of the wall centre on the board
/// size = [0.004, 0.05]    # m, (x, z) extent of the wall footprint
/// height = 0.03           # m, height above the board top (default 0.03)
/// ```
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Free text shown in reports (optional).
    #[serde(default)]
    pub description: String,
    /// Side length of the square board in metres (default 0.2 = 20 cm).
    #[serde(default = "default_board_size")]
    pub board_size: f64,
    /// The walls: axis-aligned boxes standing on the board.
    #[serde(default)]
    pub walls: Vec<WallSpec>,
}

/// One wall: an axis-aligned box standing on the board top.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// `(x, z)` of the wall centre, metres, board frame (board centre at the origin).
    pub center: [f64; 2],
    /// `(x, z)` extent of the footprint, metres; both positive.
    pub size: [f64; 2],
    /// Height above the board top surface, metres (default 0.03 = 3 cm).
    #[serde(default = "default_wall_height")]
    pub height: f64,
}

fn default_board_size() -> f64 {
    0.2
}
fn default_wall_height() -> f64 {
    0.03
}

/// A validated scene (one environment).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Scene {
    /// Scene name (the file stem, e.g. `env2`); prefix of task ids.
    pub name: String,
    /// The parsed description.
    pub spec: SceneFile,
}

impl Scene {
    /// Parse and validate a scene from TOML text; `name` is used in ids and error messages.
    pub fn from_toml_str(name: &str, text: &str) -> Result<Scene, SceneError> {
        let spec: SceneFile = toml::from_str(text).map_err(|e| {
            SceneError::malformed("scene", name, e.message(), e.span().map(|s| s.start), text)
        })?;
        Scene::new(name, spec)
    }

    /// Validate a parsed description.
    pub fn new(name: &str, spec: SceneFile) -> Result<Scene, SceneError> {
        let bad = |field: String, message: &str| SceneError::invalid("scene", name, field, message);
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(bad(
                "name".into(),
                "scene names must be non-empty ASCII letters, digits or _",
            ));
        }
        if !(spec.board_size.is_finite() && spec.board_size > 0.05 && spec.board_size <= 2.0) {
            return Err(bad("board_size".into(), "must be between 0.05 and 2 m"));
        }
        let half = spec.board_size / 2.0;
        for (k, w) in spec.walls.iter().enumerate() {
            if !(w.size.iter().all(|v| v.is_finite() && *v > 0.0)) {
                return Err(bad(format!("walls[{k}].size"), "sizes must be positive"));
            }
            if !(w.height.is_finite() && w.height > 0.0) {
                return Err(bad(format!("walls[{k}].height"), "must be positive"));
            }
            if !w.center.iter().all(|v| v.is_finite()) {
                return Err(bad(format!("walls[{k}].center"), "must be finite"));
            }
            for a in 0..2 {
                let (lo, hi) = (w.center[a] - w.size[a] / 2.0, w.center[a] + w.size[a] / 2.0);
                if lo < -half - 1e-9 || hi > half + 1e-9 {
                    return Err(bad(
                        format!("walls[{k}].center"),
                        "wall extends beyond the board",
                    ));
                }
            }
        }
        Ok(Scene {
            name: name.to_string(),
            spec,
        })
    }

    /// Whether a slot centred at `(x, z)` fits: its opening (1.2 cm square) keeps `wall_margin`
    /// metres from every wall footprint and its centre keeps `edge_margin` metres from the board
    /// edge.
    pub fn slot_fits(&self, x: f64, z: f64, wall_margin: f64, edge_margin: f64) -> bool {
        let h = self.spec.board_size / 2.0 - edge_margin;
        if x.abs() > h || z.abs() > h {
            return false;
        }
        let clear = SLOT_HALF + wall_margin;
        !self.spec.walls.iter().any(|w| {
            (x - w.center[0]).abs() < w.size[0] / 2.0 + clear
                && (z - w.center[1]).abs() < w.size[1] / 2.0 + clear
        })
    }

    /// Fraction of the board area where a slot fits (see [`Scene::slot_fits`]), estimated on a
    /// 1 mm lattice; 0 means the scene admits no task.
    pub fn slot_area_fraction(&self, wall_margin: f64, edge_margin: f64) -> f64 {
        let n = (self.spec.board_size / 0.001).round().max(1.0) as usize;
        let h = self.spec.board_size / 2.0;
        let step = self.spec.board_size / n as f64;
        let mut fits = 0usize;
        for i in 0..n {
            for j in 0..n {
                let (x, z) = (-h + step * (i as f64 + 0.5), -h + step * (j as f64 + 0.5));
                fits += usize::from(self.slot_fits(x, z, wall_margin, edge_margin));
            }
        }
        fits as f64 / (n * n) as f64
    }

    /// Distance from `(x, z)` (at half the wall height range, 5 mm above the board) to the nearest
    /// wall face along each of `+x, -x, +z, -z`, by parry ray casts, capped at `cap` metres.
    pub fn wall_distances(&self, x: f64, z: f64, cap: f64) -> [f64; 4] {
        let dirs = [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)];
        let mut out = [cap; 4];
        for (d, (dx, dz)) in dirs.iter().enumerate() {
            let ray = Ray::new(
                Vector::new(x as f32, 0.005, z as f32),
                Vector::new(*dx, 0.0, *dz),
            );
            for w in &self.spec.walls {
                let cub = Cuboid::new(Vector::new(
                    w.size[0] as f32 / 2.0,
                    w.height as f32 / 2.0,
                    w.size[1] as f32 / 2.0,
                ));
                let pose = Pose::from_translation(Vector::new(
                    w.center[0] as f32,
                    w.height as f32 / 2.0,
                    w.center[1] as f32,
                ));
                if let Some(t) = cub.cast_ray(&pose, &ray, cap as f32, true) {
                    out[d] = out[d].min(f64::from(t));
                }
            }
        }
        out
    }
}

/// Half side of the square slot opening, metres (1.2 cm slot).
pub const SLOT_HALF: f64 = 0.006;
/// Slot depth, metres (2 cm).
pub const SLOT_DEPTH: f64 = 0.02;
/// Half side of the block's square cross-section, metres (1 cm block).
pub const BLOCK_HALF: f64 = 0.005;
/// Block length, metres (6 cm).
pub const BLOCK_LENGTH: f64 = 0.06;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_valid_scene_and_casts_rays() {
        let s = Scene::from_toml_str(
            "t",
            "[[walls]]\ncenter = [0.0, -0.075]\nsize = [0.004, 0.05]\n",
        )
        .unwrap();
        let (x, z) = (-0.0137, -0.075);
        let d = s.wall_distances(x, z, 0.1);
        assert!((d[0] - 0.0117).abs() < 1e-5, "{d:?}");
        assert_eq!(d[1], 0.1);
        assert!(s.slot_fits(x, z, 0.002, 0.02));
        // Opening 1.2 cm square: centre 7.9 mm from the wall face leaves 1.9 mm < 2 mm.
        assert!(!s.slot_fits(-0.0099, -0.075, 0.002, 0.02));
        assert!(
            !s.slot_fits(-0.0137, -0.0801, 0.002, 0.02),
            "too close to the edge"
        );
        let f = s.slot_area_fraction(0.002, 0.02);
        assert!(f > 0.5 && f < 0.64, "{f}");
    }

    #[test]
    fn malformed_scenes_are_clear_errors() {
        let e = Scene::from_toml_str("t", "walls = 3")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("scene t: malformed TOML"), "{e}");
        let e = Scene::from_toml_str("t", "colour = 1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field"), "{e}");
        let e = Scene::from_toml_str("t", "[[walls]]\ncenter = [0.0, 0.0]\nsize = [0.0, 0.05]\n")
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "scene t: field walls[0].size: sizes must be positive"
        );
        let e = Scene::from_toml_str(
            "t",
            "[[walls]]\ncenter = [0.099, 0.0]\nsize = [0.004, 0.05]\n",
        )
        .unwrap_err();
        assert!(e.to_string().contains("walls[0].center"), "{e}");
        let e = Scene::from_toml_str("t", "cells = 4").unwrap_err();
        assert!(e.to_string().contains("unknown field"), "{e}");
    }
}

//! Parts: sets of Lego bricks on the 8 mm stud grid, parsed from TOML text.
//!
//! A part file lists brick rectangles in stud units; the part is the union of their studs
//! (bricks may overlap, as stacked bricks do). Coordinates of the *grasp frame* (SI, metres):
//! origin at the centre of the part's axis-aligned bounding box, `x` along its columns, `y` along
//! its rows; the robot is given this frame (the paper's bounding box and grasp location).

use serde::{Deserialize, Serialize};

/// Distance between neighbouring studs, metres (8 mm, the Lego module).
pub const STUD_PITCH_M: f64 = 0.008;
/// Largest extent of a part along either axis, studs (24 studs = 19.2 cm).
pub const MAX_PART_STUDS: i64 = 24;

/// Errors when parsing or validating a part file: the TOML error every domain's file shares
/// (kind `part`); messages are one line and name the part and the field.
pub type PartError = adl_text::TomlError;

/// The on-disk part description (`scenes/lego/*.toml`). Unknown fields are rejected.
///
/// ```toml
/// description = "L of two 2-stud-wide arms"
/// [[bricks]]
/// x = 0   # studs, column of the brick's first stud (0..=23)
/// y = 0   # studs, row of the brick's first stud (0..=23)
/// w = 6   # studs along x (1..=24)
/// h = 2   # studs along y (1..=24)
/// ```
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PartFile {
    /// Free text shown in reports (optional).
    #[serde(default)]
    pub description: String,
    /// The bricks, at least one.
    pub bricks: Vec<BrickSpec>,
}

/// One brick: a `w` x `h` rectangle of studs whose first stud is at column `x`, row `y`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct BrickSpec {
    /// Column of the first stud (studs, 0-based).
    pub x: i64,
    /// Row of the first stud (studs, 0-based).
    pub y: i64,
    /// Width along x, studs (at least 1).
    pub w: i64,
    /// Height along y, studs (at least 1).
    pub h: i64,
}

/// A validated part: its studs, normalised so that the bounding box starts at column 0, row 0.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Part {
    /// Part name (the file stem, e.g. `l-6x6`); prefix of task ids.
    pub name: String,
    /// The parsed description.
    pub spec: PartFile,
    /// Bounding-box width, studs.
    pub cols: i64,
    /// Bounding-box height, studs.
    pub rows: i64,
    /// Occupancy of the bounding box, row-major (`occupied[row * cols + col]`).
    occupied: Vec<bool>,
}

impl Part {
    /// Parse and validate a part from TOML text; `name` is used in ids and error messages.
    pub fn from_toml_str(name: &str, text: &str) -> Result<Part, PartError> {
        let spec: PartFile = toml::from_str(text).map_err(|e| {
            PartError::malformed("part", name, e.message(), e.span().map(|s| s.start), text)
        })?;
        Part::new(name, spec)
    }

    /// Validate a parsed description: a name of letters, digits, `-` and `_`; at least one
    /// brick; every brick at a column and row in `0..24` with a width and height of at least 1
    /// inside the 24 x 24 stud limit; the studs 4-connected (one piece).
    pub fn new(name: &str, spec: PartFile) -> Result<Part, PartError> {
        let bad = |field: String, message: String| PartError::invalid("part", name, field, message);
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(bad(
                "name".into(),
                "must be letters, digits, '-' or '_' (it is the file stem)".into(),
            ));
        }
        if spec.bricks.is_empty() {
            return Err(bad(
                "bricks".into(),
                "a part needs at least one brick".into(),
            ));
        }
        let max = MAX_PART_STUDS;
        for (k, b) in spec.bricks.iter().enumerate() {
            for (field, v, lo, hi) in [("x", b.x, 0, max - 1), ("y", b.y, 0, max - 1)] {
                if !(lo..=hi).contains(&v) {
                    return Err(bad(
                        format!("bricks[{k}].{field}"),
                        format!("{v} is outside {lo}..={hi} studs"),
                    ));
                }
            }
            for (field, v) in [("w", b.w), ("h", b.h)] {
                if !(1..=max).contains(&v) {
                    return Err(bad(
                        format!("bricks[{k}].{field}"),
                        format!("{v} is outside 1..={max} studs"),
                    ));
                }
            }
            if b.x + b.w > max || b.y + b.h > max {
                return Err(bad(
                    format!("bricks[{k}]"),
                    format!("reaches beyond the {max} x {max} stud limit"),
                ));
            }
        }
        let x0 = spec.bricks.iter().map(|b| b.x).min().unwrap_or(0);
        let y0 = spec.bricks.iter().map(|b| b.y).min().unwrap_or(0);
        let cols = spec.bricks.iter().map(|b| b.x + b.w).max().unwrap_or(1) - x0;
        let rows = spec.bricks.iter().map(|b| b.y + b.h).max().unwrap_or(1) - y0;
        let mut occupied = vec![false; (cols * rows) as usize];
        for b in &spec.bricks {
            for r in b.y - y0..b.y - y0 + b.h {
                for c in b.x - x0..b.x - x0 + b.w {
                    occupied[(r * cols + c) as usize] = true;
                }
            }
        }
        let part = Part {
            name: name.to_string(),
            spec,
            cols,
            rows,
            occupied,
        };
        if !part.is_connected() {
            return Err(bad(
                "bricks".into(),
                "the studs are not one connected piece (bricks must touch side by side)".into(),
            ));
        }
        Ok(part)
    }

    fn is_connected(&self) -> bool {
        let cells: Vec<(i64, i64)> = self.studs().collect();
        let Some(&start) = cells.first() else {
            return false;
        };
        let mut seen = vec![false; self.occupied.len()];
        let mut stack = vec![start];
        seen[(start.1 * self.cols + start.0) as usize] = true;
        let mut count = 0;
        while let Some((c, r)) = stack.pop() {
            count += 1;
            for (dc, dr) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let (nc, nr) = (c + dc, r + dr);
                if self.has_stud(nc, nr) && !seen[(nr * self.cols + nc) as usize] {
                    seen[(nr * self.cols + nc) as usize] = true;
                    stack.push((nc, nr));
                }
            }
        }
        count == cells.len()
    }

    /// Whether column `col`, row `row` of the bounding box holds a stud.
    pub fn has_stud(&self, col: i64, row: i64) -> bool {
        (0..self.cols).contains(&col)
            && (0..self.rows).contains(&row)
            && self.occupied[(row * self.cols + col) as usize]
    }

    /// The studs as `(col, row)`, row-major.
    pub fn studs(&self) -> impl Iterator<Item = (i64, i64)> + '_ {
        (0..self.rows)
            .flat_map(move |r| (0..self.cols).map(move |c| (c, r)))
            .filter(|&(c, r)| self.has_stud(c, r))
    }

    /// Number of studs.
    pub fn n_studs(&self) -> usize {
        self.occupied.iter().filter(|&&o| o).count()
    }

    /// Bounding-box `(width, height)` in metres (`cols * 8 mm`, `rows * 8 mm`).
    pub fn size_m(&self) -> [f64; 2] {
        [
            self.cols as f64 * STUD_PITCH_M,
            self.rows as f64 * STUD_PITCH_M,
        ]
    }

    /// Stud centres in the grasp frame, metres.
    pub fn stud_centres_m(&self) -> Vec<[f64; 2]> {
        self.studs()
            .map(|(c, r)| {
                [
                    (c as f64 + 0.5) * STUD_PITCH_M - 0.5 * self.cols as f64 * STUD_PITCH_M,
                    (r as f64 + 0.5) * STUD_PITCH_M - 0.5 * self.rows as f64 * STUD_PITCH_M,
                ]
            })
            .collect()
    }

    /// Distance from the point `p` (grasp frame, metres) to the part's footprint (0 on it),
    /// when it is less than one stud pitch; `None` farther away.
    pub fn distance_within_pitch_m(&self, p: [f64; 2]) -> Option<f64> {
        let gx = p[0] / STUD_PITCH_M + 0.5 * self.cols as f64;
        let gy = p[1] / STUD_PITCH_M + 0.5 * self.rows as f64;
        if !gx.is_finite() || !gy.is_finite() {
            return None;
        }
        let (c, r) = (gx.floor() as i64, gy.floor() as i64);
        let mut best: Option<f64> = None;
        for dr in -1..=1 {
            for dc in -1..=1 {
                let (nc, nr) = (c + dc, r + dr);
                if !self.has_stud(nc, nr) {
                    continue;
                }
                let dx = (nc as f64 - gx).max(gx - (nc + 1) as f64).max(0.0);
                let dy = (nr as f64 - gy).max(gy - (nr + 1) as f64).max(0.0);
                let d = (dx * dx + dy * dy).sqrt() * STUD_PITCH_M;
                if d < STUD_PITCH_M && best.is_none_or(|b| d < b) {
                    best = Some(d);
                }
            }
        }
        best
    }

    /// Whether the point `p` (grasp frame, metres) lies on the part's footprint (on a stud's
    /// 8 mm x 8 mm cell).
    pub fn covers_point(&self, p: [f64; 2]) -> bool {
        let c = ((p[0] / STUD_PITCH_M) + 0.5 * self.cols as f64).floor();
        let r = ((p[1] / STUD_PITCH_M) + 0.5 * self.rows as f64).floor();
        c.is_finite() && r.is_finite() && self.has_stud(c as i64, r as i64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_l_has_its_studs_and_size() {
        let p = Part::from_toml_str(
            "l",
            "[[bricks]]\nx = 2\ny = 1\nw = 3\nh = 1\n[[bricks]]\nx = 2\ny = 2\nw = 1\nh = 2\n",
        )
        .unwrap();
        assert_eq!((p.cols, p.rows, p.n_studs()), (3, 3, 5));
        assert_eq!(p.size_m(), [0.024, 0.024]);
        assert!(p.covers_point([-0.01, -0.01]) && !p.covers_point([0.01, 0.01]));
        assert_eq!(p.distance_within_pitch_m([-0.01, -0.01]), Some(0.0));
        let d = p.distance_within_pitch_m([0.006, -0.002]).unwrap();
        assert!((d - 0.002).abs() < 1e-12, "{d}");
        assert_eq!(p.distance_within_pitch_m([0.03, 0.03]), None);
        let c = p.stud_centres_m();
        assert!((c[0][0] + 0.008).abs() < 1e-12 && (c[0][1] + 0.008).abs() < 1e-12);
    }

    #[test]
    fn bad_files_name_the_field() {
        let err = |text: &str| Part::from_toml_str("p", text).unwrap_err().to_string();
        assert!(err("").contains("malformed TOML"), "{}", err(""));
        assert!(err("bricks = []").contains("field bricks:"));
        let e = err("[[bricks]]\nx = 0\ny = 0\nw = 0\nh = 1\n");
        assert!(e.contains("bricks[0].w"), "{e}");
        let e = err("[[bricks]]\nx = -1\ny = 0\nw = 1\nh = 1\n");
        assert!(e.contains("bricks[0].x"), "{e}");
        let e = err("[[bricks]]\nx = 20\ny = 0\nw = 8\nh = 1\n");
        assert!(e.contains("bricks[0]") && e.contains("limit"), "{e}");
        let e = err("[[bricks]]\nx = 0\ny = 0\nw = 1\nh = 1\ncolour = 2\n");
        assert!(e.contains("malformed") && e.contains("colour"), "{e}");
        let e =
            err("[[bricks]]\nx = 0\ny = 0\nw = 1\nh = 1\n[[bricks]]\nx = 3\ny = 3\nw = 1\nh = 1\n");
        assert!(e.contains("connected"), "{e}");
        let e = err("[[bricks]]\nx = 0\ny = 0\nw = \"two\"\nh = 1\n");
        assert!(e.contains("malformed") && !e.contains('\n'), "{e}");
        assert!(Part::from_toml_str("a b", "[[bricks]]\nx = 0\ny = 0\nw = 1\nh = 1\n").is_err());
    }
}

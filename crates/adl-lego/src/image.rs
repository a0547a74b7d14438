//! Task images: a top-down binary camera image of a part, and the 66-D features read from it.
//!
//! Rendering one image (all parameters in [`RenderConfig`], their defaults in brackets):
//! 1. **Pose.** From the image's seed: an in-plane rotation uniform in `±rotation_max_rad`
//!    [15°], a scale jitter uniform in `1 ± scale_jitter` [±10 %, the camera's height varying],
//!    and an offset of the part's centre from the image centre uniform in `±offset_max_px` [12
//!    px] along each axis.
//! 2. **Render.** A square `canvas_px` [160] pixel image at `px_per_m` [500 px/m, 2 mm pixels]
//!    times the scale: a pixel is foreground (intensity 1) when its centre lies on a stud cell
//!    of the part, else background (0). Image columns run along the camera's x axis, rows along
//!    its y axis; the part's grasp frame is rotated by the pose's angle in it.
//! 3. **Pixel noise.** Gaussian noise of standard deviation `pixel_noise` [0.2] is added to
//!    every pixel's intensity (about 0.6 % of the pixels end on the wrong side of the threshold).
//! 4. **Binarise** at intensity 0.5.
//! 5. **Crop** to the bounding box of the largest 4-connected foreground component (the part;
//!    isolated noise pixels elsewhere are ignored, noise next to or inside the part is kept).
//! 6. **Resize** the crop to `grid` x `grid` [8 x 8] by area averaging: each output cell is the
//!    fraction of foreground pixels under it (fractional pixel overlaps weighted), in `[0, 1]`.
//!
//! The features are those 64 values (`img_r0_c0` .. `img_r7_c7`, row-major) followed by the
//! part's original size in the image: the crop's width and height in metres at the nominal
//! scale (`crop_w_m`, `crop_h_m`; the scale jitter shows in them as a ±10 % error, the rotation
//! enlarges them) — the paper's 66-D feature vector.

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::part::Part;

/// Camera and image processing settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RenderConfig {
    /// Side of the square camera image, pixels (default 160: 32 cm at 2 mm pixels).
    pub canvas_px: usize,
    /// Nominal resolution, pixels per metre (default 500: 2 mm pixels).
    pub px_per_m: f64,
    /// Largest in-plane rotation of a part in an image, radians (default 15° = 0.2618): the
    /// part lies roughly aligned with the camera, the user's bounding box gives its exact pose.
    pub rotation_max_rad: f64,
    /// Relative scale jitter: the scale is uniform in `1 ± scale_jitter` (default 0.1).
    pub scale_jitter: f64,
    /// Largest offset of the part's centre from the image centre along each axis, pixels
    /// (default 12).
    pub offset_max_px: f64,
    /// Standard deviation of the Gaussian pixel noise added to intensities 0 and 1 before
    /// binarising at 0.5 (default 0.2).
    pub pixel_noise: f64,
    /// Side of the resized image, cells (default 8: 64 image features).
    pub grid: usize,
}

impl Default for RenderConfig {
    fn default() -> Self {
        Self {
            canvas_px: 160,
            px_per_m: 500.0,
            rotation_max_rad: 15f64.to_radians(),
            scale_jitter: 0.1,
            offset_max_px: 12.0,
            pixel_noise: 0.2,
            grid: 8,
        }
    }
}

/// Where a part lies in one image (drawn by [`Pose::sample`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// In-plane rotation of the grasp frame in the image, radians.
    pub rotation_rad: f64,
    /// Scale factor on the nominal resolution (1 = `px_per_m`).
    pub scale: f64,
    /// Offset of the part's centre from the image centre, pixels `(column, row)`.
    pub offset_px: [f64; 2],
    /// Seed of the image's pixel noise.
    pub noise_seed: u64,
}

impl Pose {
    /// Draw a pose as step 1 of the module docs says, deterministically from `seed`.
    pub fn sample(config: &RenderConfig, seed: u64) -> Pose {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sym = |rng: &mut ChaCha8Rng, a: f64| {
            if a > 0.0 {
                rng.random_range(-a..=a)
            } else {
                0.0
            }
        };
        let rotation_rad = sym(&mut rng, config.rotation_max_rad);
        let scale = 1.0 + sym(&mut rng, config.scale_jitter);
        let offset_px = [
            sym(&mut rng, config.offset_max_px),
            sym(&mut rng, config.offset_max_px),
        ];
        Pose {
            rotation_rad,
            scale,
            offset_px,
            noise_seed: rng.next_u64(),
        }
    }
}

/// A rendered, binarised image with the part's component found (steps 2-5).
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Side of the square image, pixels.
    pub side: usize,
    /// Binarised pixels, row-major.
    pub binary: Vec<bool>,
    /// Pixels of the largest 4-connected foreground component, row-major.
    pub part: Vec<bool>,
    /// Bounding box of the part's component: `[col0, row0, col1, row1]` (exclusive ends).
    pub bbox: [usize; 4],
}

/// Render `part` in `pose` (steps 2-5 of the module docs).
pub fn render(part: &Part, pose: &Pose, config: &RenderConfig) -> Image {
    let side = config.canvas_px.max(1);
    let mut noise_rng = ChaCha8Rng::seed_from_u64(pose.noise_seed);
    let noise = Normal::new(0.0, config.pixel_noise.max(0.0)).ok();
    let mut binary = vec![false; side * side];
    for row in 0..side {
        for col in 0..side {
            let p = pixel_to_grasp(config, pose, col as f64 + 0.5, row as f64 + 0.5);
            let intensity = f64::from(u8::from(part.covers_point(p)));
            let n = noise.map_or(0.0, |d| d.sample(&mut noise_rng));
            binary[row * side + col] = intensity + n > 0.5;
        }
    }
    let (part_mask, bbox) = largest_component(&binary, side);
    Image {
        side,
        binary,
        part: part_mask,
        bbox,
    }
}

/// The grasp-frame point (metres) under image position `(col, row)` (pixels) for `pose`.
pub fn pixel_to_grasp(config: &RenderConfig, pose: &Pose, col: f64, row: f64) -> [f64; 2] {
    let centre = config.canvas_px as f64 / 2.0;
    let per_m = config.px_per_m * pose.scale;
    let dx = (col - centre - pose.offset_px[0]) / per_m;
    let dy = (row - centre - pose.offset_px[1]) / per_m;
    let (s, c) = pose.rotation_rad.sin_cos();
    // The grasp frame is rotated by +rotation in the image: undo it.
    [c * dx + s * dy, -s * dx + c * dy]
}

/// The image position `(col, row)` (pixels) of the grasp-frame point `p` (metres) for `pose`:
/// the inverse of [`pixel_to_grasp`].
pub fn grasp_to_pixel(config: &RenderConfig, pose: &Pose, p: [f64; 2]) -> [f64; 2] {
    let centre = config.canvas_px as f64 / 2.0;
    let per_m = config.px_per_m * pose.scale;
    let (s, c) = pose.rotation_rad.sin_cos();
    let (dx, dy) = (c * p[0] - s * p[1], s * p[0] + c * p[1]);
    [
        centre + pose.offset_px[0] + dx * per_m,
        centre + pose.offset_px[1] + dy * per_m,
    ]
}

fn largest_component(binary: &[bool], side: usize) -> (Vec<bool>, [usize; 4]) {
    let mut label = vec![usize::MAX; binary.len()];
    let mut best: (usize, usize) = (0, usize::MAX); // (size, label)
    let mut next = 0;
    let mut stack = Vec::new();
    for start in 0..binary.len() {
        if !binary[start] || label[start] != usize::MAX {
            continue;
        }
        let mut size = 0;
        label[start] = next;
        stack.push(start);
        while let Some(k) = stack.pop() {
            size += 1;
            let (r, c) = (k / side, k % side);
            let mut visit = |n: usize| {
                if binary[n] && label[n] == usize::MAX {
                    label[n] = next;
                    stack.push(n);
                }
            };
            if c + 1 < side {
                visit(k + 1);
            }
            if c > 0 {
                visit(k - 1);
            }
            if r + 1 < side {
                visit(k + side);
            }
            if r > 0 {
                visit(k - side);
            }
        }
        if size > best.0 {
            best = (size, next);
        }
        next += 1;
    }
    let mask: Vec<bool> = label.iter().map(|&l| l == best.1).collect();
    let (mut c0, mut r0, mut c1, mut r1) = (side, side, 0, 0);
    for (k, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        let (r, c) = (k / side, k % side);
        c0 = c0.min(c);
        r0 = r0.min(r);
        c1 = c1.max(c + 1);
        r1 = r1.max(r + 1);
    }
    if c1 == 0 {
        // An empty image (only possible with absurd noise settings): a zero-size box.
        (c0, r0, c1, r1) = (0, 0, 0, 0);
    }
    (mask, [c0, r0, c1, r1])
}

/// Area-averaging weights of `n` output cells over an input span of `len` pixels: `w[k][i]`
/// is the overlap of pixel `i` with output cell `k` (in pixels).
fn area_weights(len: usize, n: usize) -> Vec<Vec<f64>> {
    let step = len as f64 / n as f64;
    (0..n)
        .map(|k| {
            let (a, b) = (k as f64 * step, (k + 1) as f64 * step);
            (0..len)
                .map(|i| (b.min(i as f64 + 1.0) - a.max(i as f64)).max(0.0))
                .collect()
        })
        .collect()
}

impl Image {
    /// Step 6: the crop resized to `grid` x `grid` by area averaging, row-major, in `[0, 1]`.
    pub fn resized(&self, grid: usize) -> Vec<f64> {
        let [c0, r0, c1, r1] = self.bbox;
        let (w, h) = (c1 - c0, r1 - r0);
        if w == 0 || h == 0 || grid == 0 {
            return vec![0.0; grid * grid];
        }
        let (wx, wy) = (area_weights(w, grid), area_weights(h, grid));
        let mut out = Vec::with_capacity(grid * grid);
        for row_w in &wy {
            for col_w in &wx {
                let mut sum = 0.0;
                let mut total = 0.0;
                for (j, &a) in row_w.iter().enumerate().filter(|(_, a)| **a > 0.0) {
                    for (i, &b) in col_w.iter().enumerate().filter(|(_, b)| **b > 0.0) {
                        total += a * b;
                        if self.binary[(r0 + j) * self.side + c0 + i] {
                            sum += a * b;
                        }
                    }
                }
                out.push(if total > 0.0 { sum / total } else { 0.0 });
            }
        }
        out
    }

    /// Centres of the part component's pixels, `(col, row)` in pixels.
    pub fn part_pixels(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.part
            .iter()
            .enumerate()
            .filter(|(_, p)| **p)
            .map(|(k, _)| ((k % self.side) as f64 + 0.5, (k / self.side) as f64 + 0.5))
    }
}

/// The feature names: `img_r0_c0` .. `img_r{g-1}_c{g-1}` (row-major), `crop_w_m`, `crop_h_m`.
pub fn feature_names(grid: usize) -> Vec<String> {
    let mut names: Vec<String> = (0..grid)
        .flat_map(|r| (0..grid).map(move |c| format!("img_r{r}_c{c}")))
        .collect();
    names.push("crop_w_m".into());
    names.push("crop_h_m".into());
    names
}

/// The features of a rendered image (module docs): the resized crop, then the crop's width and
/// height in metres at the nominal resolution.
pub fn features(image: &Image, config: &RenderConfig) -> Vec<f64> {
    let mut f = image.resized(config.grid);
    let [c0, r0, c1, r1] = image.bbox;
    f.push((c1 - c0) as f64 / config.px_per_m);
    f.push((r1 - r0) as f64 / config.px_per_m);
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plate() -> Part {
        Part::from_toml_str("p", "[[bricks]]\nx = 0\ny = 0\nw = 8\nh = 4\n").unwrap()
    }

    #[test]
    fn an_unrotated_noiseless_plate_fills_its_crop() {
        let config = RenderConfig {
            pixel_noise: 0.0,
            ..RenderConfig::default()
        };
        let pose = Pose {
            rotation_rad: 0.0,
            scale: 1.0,
            offset_px: [0.0, 0.0],
            noise_seed: 1,
        };
        let image = render(&plate(), &pose, &config);
        let f = features(&image, &config);
        assert_eq!(f.len(), 66);
        assert!(f[..64].iter().all(|&v| v == 1.0), "{f:?}");
        // 64 mm x 32 mm at 2 mm pixels.
        assert!((f[64] - 0.064).abs() < 1e-12 && (f[65] - 0.032).abs() < 1e-12);
    }

    #[test]
    fn the_same_seed_gives_the_same_image_and_noise_is_cropped_away() {
        let config = RenderConfig::default();
        let a = render(&plate(), &Pose::sample(&config, 7), &config);
        assert_eq!(a, render(&plate(), &Pose::sample(&config, 7), &config));
        assert_ne!(a, render(&plate(), &Pose::sample(&config, 8), &config));
        let f = features(&a, &config);
        // The crop is the plate's rotated box, not the noise speckled over the whole image.
        assert!(f[64] < 0.09 && f[65] < 0.07, "{f:?}");
        assert!(f.iter().all(|v| v.is_finite() && *v >= 0.0));
    }

    #[test]
    fn grasp_to_pixel_inverts_pixel_to_grasp() {
        let config = RenderConfig::default();
        let pose = Pose::sample(&config, 3);
        for (col, row) in [(10.5, 20.5), (80.0, 80.0), (151.5, 3.5)] {
            let [c, r] = grasp_to_pixel(&config, &pose, pixel_to_grasp(&config, &pose, col, row));
            assert!((c - col).abs() < 1e-9 && (r - row).abs() < 1e-9, "{c} {r}");
        }
    }

    #[test]
    fn area_weights_sum_to_the_span() {
        for (len, n) in [(4, 8), (24, 8), (13, 8)] {
            let w = area_weights(len, n);
            let total: f64 = w.iter().flatten().sum();
            assert!((total - len as f64).abs() < 1e-9);
        }
    }
}

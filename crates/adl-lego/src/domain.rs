//! [`Lego`]: the Lego stacking domain (ground set of part images, features, learning,
//! execution) implementing [`adl_domain::Domain`].

use adl_domain::{Domain, derive_seed};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::image::{self, Image, Pose, RenderConfig};
use crate::part::Part;
use crate::skill::{self, Skill, TapConfig};

/// A task: stack one part, seen in one of its images.
///
/// Its id is `<part>#<image>`, e.g. `l-6x6#3`; the image's pose and noise follow from the
/// domain's [`LegoConfig::image_seed`], the part's name and the image index.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// Name of the part (a file stem of `scenes/lego/`).
    pub part: String,
    /// Index of the image of the part, `0..images_per_part`.
    pub image: u32,
}

/// Settings of the domain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegoConfig {
    /// Images per part (default 10: with 15 parts, the paper's 150 tasks).
    pub images_per_part: u32,
    /// Seed of the images' poses and pixel noise (default 1); fixed, like the paper's captured
    /// photographs, whatever the seed of a gen-data run.
    pub image_seed: u64,
    /// Camera and image processing.
    pub render: RenderConfig,
    /// Coverage simulation of tapping.
    pub tap: TapConfig,
}

impl Default for LegoConfig {
    fn default() -> Self {
        Self {
            images_per_part: 10,
            image_seed: 1,
            render: RenderConfig::default(),
            tap: TapConfig::default(),
        }
    }
}

/// Errors when building the domain.
#[derive(Debug, thiserror::Error)]
pub enum LegoError {
    /// No parts were given.
    #[error("the Lego domain needs at least one part")]
    NoParts,
    /// Two parts share a name.
    #[error("two parts are named {0}")]
    DuplicatePart(String),
    /// A setting is out of range.
    #[error("setting {field}: {message}")]
    Invalid {
        /// The setting, e.g. `images_per_part`.
        field: String,
        /// What is wrong.
        message: String,
    },
}

/// The Lego stacking domain: D is uniform over the ground set (every image of every part).
#[derive(Clone, Debug)]
pub struct Lego {
    parts: Vec<Part>,
    /// The settings.
    pub config: LegoConfig,
    ground: Vec<Task>,
}

/// FNV-1a hash of a part name: a stable seed path element that does not depend on which other
/// parts the domain holds.
fn name_hash(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

impl Lego {
    /// The domain over `parts` with default settings.
    pub fn new(parts: Vec<Part>) -> Result<Lego, LegoError> {
        Lego::with_config(parts, LegoConfig::default())
    }

    /// The domain over `parts` (sorted by name) with `config`.
    pub fn with_config(mut parts: Vec<Part>, config: LegoConfig) -> Result<Lego, LegoError> {
        if parts.is_empty() {
            return Err(LegoError::NoParts);
        }
        parts.sort_by(|a, b| a.name.cmp(&b.name));
        for w in parts.windows(2) {
            if w[0].name == w[1].name {
                return Err(LegoError::DuplicatePart(w[0].name.clone()));
            }
        }
        let invalid = |field: &str, message: &str| LegoError::Invalid {
            field: field.into(),
            message: message.into(),
        };
        if config.images_per_part == 0 {
            return Err(invalid("images_per_part", "must be at least 1"));
        }
        let r = &config.render;
        if r.canvas_px < 16 || r.canvas_px > 4096 || r.grid == 0 || r.grid > r.canvas_px {
            return Err(invalid(
                "render",
                "canvas_px must be in 16..=4096 and grid in 1..=canvas_px",
            ));
        }
        let render_ok = r.px_per_m > 0.0
            && r.px_per_m.is_finite()
            && (0.0..1.0).contains(&r.scale_jitter)
            && r.rotation_max_rad >= 0.0
            && r.offset_max_px >= 0.0
            && r.pixel_noise >= 0.0;
        if !render_ok {
            return Err(invalid(
                "render",
                "px_per_m must be positive, scale_jitter in [0, 1), the rest non-negative",
            ));
        }
        let t = &config.tap;
        if !(t.effect_radius_m > 0.0 && t.learn_margin_m >= 0.0 && t.tap_noise_m >= 0.0)
            || t.learn_margin_m >= t.effect_radius_m
            || !(0.0..=crate::part::STUD_PITCH_M).contains(&t.pad_radius_m)
            || t.tap_inset_m < 0.0
        {
            return Err(invalid(
                "tap",
                "effect_radius_m must be positive, learn_margin_m in [0, effect_radius_m), pad_radius_m in [0, 0.008], tap_noise_m and tap_inset_m non-negative",
            ));
        }
        let ground = parts
            .iter()
            .flat_map(|p| {
                (0..config.images_per_part).map(|image| Task {
                    part: p.name.clone(),
                    image,
                })
            })
            .collect();
        Ok(Lego {
            parts,
            config,
            ground,
        })
    }

    /// The parts, sorted by name.
    pub fn parts(&self) -> &[Part] {
        &self.parts
    }

    /// The part named `name`.
    pub fn part(&self, name: &str) -> Option<&Part> {
        self.parts
            .binary_search_by(|p| p.name.as_str().cmp(name))
            .ok()
            .map(|k| &self.parts[k])
    }

    /// The pose of a task's image.
    pub fn pose(&self, task: &Task) -> Pose {
        Pose::sample(
            &self.config.render,
            derive_seed(
                self.config.image_seed,
                &[name_hash(&task.part), u64::from(task.image)],
            ),
        )
    }

    /// The task's part and rendered image (`None` for a part the domain does not hold).
    pub fn image(&self, task: &Task) -> Option<(&Part, Pose, Image)> {
        let part = self.part(&task.part)?;
        let pose = self.pose(task);
        let image = image::render(part, &pose, &self.config.render);
        Some((part, pose, image))
    }
}

/// The top of the documented range of a skill's tap count in its description (a skill learned
/// on the committed parts taps a handful of times; more is allowed, it only normalises beyond 1).
const MAX_DESCRIBED_TAPS: f64 = 20.0;

impl Domain for Lego {
    type Task = Task;
    type Skill = Skill;

    fn name(&self) -> &str {
        "lego"
    }

    /// The task with id `<part>#<image>`, if it belongs to the domain.
    fn task_from_id(&self, id: &str) -> Option<Task> {
        let (part, image) = id.rsplit_once('#')?;
        let image: u32 = image.parse().ok()?;
        (self.part(part).is_some() && image < self.config.images_per_part).then(|| Task {
            part: part.to_string(),
            image,
        })
    }

    fn feature_names(&self) -> Vec<String> {
        image::feature_names(self.config.render.grid)
    }

    fn feature_ranges(&self) -> Vec<(f64, f64)> {
        let g = self.config.render.grid;
        let side_m = self.config.render.canvas_px as f64 / self.config.render.px_per_m;
        let mut r = vec![(0.0, 1.0); g * g];
        r.extend([(0.0, side_m), (0.0, side_m)]);
        r
    }

    /// One task of the ground set, uniformly.
    fn sample_task(&self, seed: u64) -> Task {
        let k = ChaCha8Rng::seed_from_u64(seed).random_range(0..self.ground.len());
        self.ground[k].clone()
    }

    fn ground_set(&self) -> Option<Vec<Task>> {
        Some(self.ground.clone())
    }

    fn task_id(&self, task: &Task) -> String {
        format!("{}#{}", task.part, task.image)
    }

    fn task_family(&self, task: &Task) -> String {
        task.part.clone()
    }

    /// The 66 features of the task's image; zeros for a part the domain does not hold (only
    /// possible through a hand-edited file).
    fn features(&self, task: &Task) -> Vec<f64> {
        match self.image(task) {
            Some((_, _, image)) => image::features(&image, &self.config.render),
            None => vec![0.0; self.feature_names().len()],
        }
    }

    /// How many taps the skill makes and the box they span in the grasp frame (normalised by
    /// the part's size, as the taps are): `taps`, `u_min`, `u_max`, `v_min`, `v_max`.
    fn skill_feature_names(&self) -> Vec<String> {
        ["taps", "u_min", "u_max", "v_min", "v_max"]
            .map(String::from)
            .to_vec()
    }

    fn skill_feature_ranges(&self) -> Vec<(f64, f64)> {
        vec![
            (0.0, MAX_DESCRIBED_TAPS),
            (-0.5, 0.5),
            (-0.5, 0.5),
            (-0.5, 0.5),
            (-0.5, 0.5),
        ]
    }

    /// A skill without taps spans nothing (zeros).
    fn skill_features(&self, skill: &Skill) -> Vec<f64> {
        let span = |axis: usize| {
            skill.taps.iter().fold(None, |acc: Option<(f64, f64)>, t| {
                let x = t[axis];
                Some(acc.map_or((x, x), |(lo, hi)| (lo.min(x), hi.max(x))))
            })
        };
        let (u, v) = (span(0).unwrap_or_default(), span(1).unwrap_or_default());
        vec![skill.taps.len() as f64, u.0, u.1, v.0, v.1]
    }

    /// The coverage simulation on the task's image; no taps for a part the domain does not hold.
    fn learn_skill(&self, task: &Task, seed: u64) -> Skill {
        match self.image(task) {
            Some((part, pose, image)) => skill::learn(
                part,
                &image,
                &pose,
                &self.config.render,
                &self.config.tap,
                seed,
            ),
            None => Skill { taps: Vec::new() },
        }
    }

    /// One noisy execution on the task's part (the image plays no part: the robot taps the
    /// real part); fails for a part the domain does not hold.
    fn execute(&self, skill: &Skill, task: &Task, seed: u64) -> bool {
        self.part(&task.part)
            .is_some_and(|p| skill::execute(skill, p, &self.config.tap, seed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parts() -> Vec<Part> {
        [
            ("plate-4x4", "[[bricks]]\nx = 0\ny = 0\nw = 4\nh = 4\n"),
            ("bar-1x16", "[[bricks]]\nx = 0\ny = 0\nw = 16\nh = 1\n"),
        ]
        .iter()
        .map(|(n, t)| Part::from_toml_str(n, t).unwrap())
        .collect()
    }

    #[test]
    fn a_skill_is_described_by_its_taps_and_the_box_they_span() {
        let d = Lego::new(parts()).unwrap();
        let g = d.ground_set().unwrap();
        let names = d.skill_feature_names();
        assert_eq!(names.len(), d.skill_feature_ranges().len());
        let bar = d.learn_skill(&g[0], 1);
        let plate = d.learn_skill(&g[19], 1);
        for skill in [&bar, &plate] {
            let f = d.skill_features(skill);
            assert_eq!(f.len(), names.len());
            assert_eq!(f[0], skill.taps.len() as f64);
            assert!(f[1] <= f[2] && f[3] <= f[4], "{f:?}");
            for (v, (lo, hi)) in f.iter().zip(d.skill_feature_ranges()) {
                assert!((lo..=hi).contains(v), "{names:?} {f:?}");
            }
        }
        assert_eq!(
            d.skill_features(&Skill { taps: Vec::new() }),
            [0.0; 5],
            "no taps span nothing"
        );
        let f = d.skill_features(&Skill {
            taps: vec![[-0.25, 0.1], [0.3, -0.2]],
        });
        assert_eq!(f, [2.0, -0.25, 0.3, -0.2, 0.1]);
    }

    #[test]
    fn ground_set_ids_and_features() {
        let d = Lego::new(parts()).unwrap();
        let g = d.ground_set().unwrap();
        assert_eq!(g.len(), 20);
        assert_eq!(d.task_id(&g[0]), "bar-1x16#0");
        assert_eq!(d.task_from_id("plate-4x4#9"), Some(g[19].clone()));
        assert_eq!(d.task_from_id("plate-4x4#10"), None);
        assert_eq!(d.task_from_id("nope#1"), None);
        let f = d.features(&g[3]);
        assert_eq!(f.len(), 66);
        assert_eq!(d.feature_names().len(), 66);
        assert_eq!(f, d.features(&g[3]));
        assert_ne!(f, d.features(&g[4]));
        for (v, (lo, hi)) in f.iter().zip(d.feature_ranges()) {
            assert!(*v >= lo && *v <= hi);
        }
        let s = d.sample_task(5);
        assert!(g.contains(&s));
    }

    #[test]
    fn skills_transfer_within_a_part_but_not_from_small_to_long() {
        let d = Lego::new(parts()).unwrap();
        let g = d.ground_set().unwrap();
        let rate = |skill: &Skill, task: &Task| {
            (0..50).filter(|&s| d.execute(skill, task, s)).count() as f64 / 50.0
        };
        let bar = d.learn_skill(&g[0], 1);
        let plate = d.learn_skill(&g[10], 1);
        assert!(rate(&bar, &g[5]) > 0.8);
        assert!(rate(&plate, &g[15]) > 0.8);
        assert_eq!(rate(&plate, &g[5]), 0.0);
        let unknown = Task {
            part: "nope".into(),
            image: 0,
        };
        assert!(!d.execute(&bar, &unknown, 1));
        assert_eq!(d.features(&unknown), vec![0.0; 66]);
    }

    #[test]
    fn duplicate_names_and_bad_settings_are_errors() {
        let mut p = parts();
        p.push(p[0].clone());
        assert!(matches!(Lego::new(p), Err(LegoError::DuplicatePart(_))));
        assert!(Lego::new(Vec::new()).is_err());
        let config = LegoConfig {
            images_per_part: 0,
            ..LegoConfig::default()
        };
        assert!(Lego::with_config(parts(), config).is_err());
    }
}

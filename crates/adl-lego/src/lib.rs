//! Lego stacking, the paper's second domain, as an abstract coverage-based simulation.
//!
//! A task is to pick up a part made of Lego bricks, place it on a base plate and tap it home.
//! Pick-up and place-and-wiggle are fixed; the learned skill is robust tapping: where to tap,
//! in the grasp frame, scaled by the part's size. Physics is ignored, as in the paper: a tap
//! presses every stud within 3 cm of it, and a stack succeeds when every stud is pressed.
//!
//! - [`part`]: parts as brick rectangles on the 8 mm stud grid, parsed from TOML text;
//! - [`image`]: the task images (rotation, offset, scale jitter, pixel noise, binarise, crop,
//!   resize to 8 x 8) and the 66-D features;
//! - [`skill`]: learning taps by covering the image, executing them with tap noise;
//! - [`domain`]: [`Lego`], the ground set of `parts x images` tasks, implementing
//!   [`adl_domain::Domain`].
//!
//! No file IO: part files arrive as strings. SI units (metres, radians) unless a name says
//! otherwise (`_px`, studs). Everything is a pure function of its arguments and seeds.

pub mod domain;
pub mod image;
pub mod part;
pub mod skill;

pub use domain::{Lego, LegoConfig, LegoError, Task};
pub use image::{Pose, RenderConfig};
pub use part::{MAX_PART_STUDS, Part, PartError, STUD_PITCH_M};
pub use skill::{Skill, TapConfig};

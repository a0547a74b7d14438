//! A cheap deterministic domain for tests (feature `toy`): a task is a point on a 4 x 4 grid, a
//! skill remembers its training point, and an execution succeeds with probability
//! `0.9 / (1 + d)` for the Manhattan distance `d` between the two points. Variants: a ground
//! set of the 16 points ([`Toy::with_ground_set`]), and a world where every skill always works
//! ([`Toy::always_succeeding`], to tell what a plan knows from what the world does).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::Domain;

/// The toy domain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Toy {
    /// D is uniform over the 16 grid points, given as a ground set.
    pub ground_set: bool,
    /// Every execution succeeds, whatever the skill and the task.
    pub always_succeeds: bool,
    /// Skills describe themselves (`Domain::skill_features`: the grid point they were learned
    /// on, `sx` and `sy`).
    pub described: bool,
}

impl Toy {
    /// The toy domain with its 16 grid points as a ground set.
    pub fn with_ground_set() -> Toy {
        Toy {
            ground_set: true,
            ..Toy::default()
        }
    }

    /// The toy domain in a world where every skill works on every task (same features, ids and
    /// families).
    pub fn always_succeeding() -> Toy {
        Toy {
            always_succeeds: true,
            ..Toy::default()
        }
    }

    /// The toy domain whose skills describe themselves by their grid point.
    pub fn described() -> Toy {
        Toy {
            described: true,
            ..Toy::default()
        }
    }

    /// Every grid point, row by row.
    pub fn points() -> Vec<[u8; 2]> {
        (0..4).flat_map(|x| (0..4).map(move |y| [x, y])).collect()
    }
}

impl Domain for Toy {
    type Task = [u8; 2];
    type Skill = [u8; 2];
    fn name(&self) -> &str {
        "toy"
    }
    fn feature_names(&self) -> Vec<String> {
        vec!["x".into(), "y".into()]
    }
    fn feature_ranges(&self) -> Vec<(f64, f64)> {
        vec![(0.0, 3.0), (0.0, 3.0)]
    }
    fn sample_task(&self, seed: u64) -> [u8; 2] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        [rng.random_range(0..4), rng.random_range(0..4)]
    }
    fn ground_set(&self) -> Option<Vec<[u8; 2]>> {
        self.ground_set.then(Toy::points)
    }
    fn task_id(&self, t: &[u8; 2]) -> String {
        format!("p{}{}", t[0], t[1])
    }
    fn task_from_id(&self, id: &str) -> Option<[u8; 2]> {
        let digits = id.strip_prefix('p')?.as_bytes();
        match digits {
            [x @ b'0'..=b'3', y @ b'0'..=b'3'] => Some([x - b'0', y - b'0']),
            _ => None,
        }
    }
    fn task_family(&self, t: &[u8; 2]) -> String {
        format!("row{}", t[0])
    }
    fn features(&self, t: &[u8; 2]) -> Vec<f64> {
        vec![t[0] as f64, t[1] as f64]
    }
    fn skill_feature_names(&self) -> Vec<String> {
        if self.described {
            vec!["sx".into(), "sy".into()]
        } else {
            Vec::new()
        }
    }
    fn skill_feature_ranges(&self) -> Vec<(f64, f64)> {
        if self.described {
            vec![(0.0, 3.0); 2]
        } else {
            Vec::new()
        }
    }
    fn skill_features(&self, s: &[u8; 2]) -> Vec<f64> {
        if self.described {
            vec![s[0] as f64, s[1] as f64]
        } else {
            Vec::new()
        }
    }
    fn learn_skill(&self, t: &[u8; 2], _seed: u64) -> [u8; 2] {
        *t
    }
    fn execute(&self, s: &[u8; 2], t: &[u8; 2], seed: u64) -> bool {
        if self.always_succeeds {
            return true;
        }
        let d = (s[0] as i32 - t[0] as i32).abs() + (s[1] as i32 - t[1] as i32).abs();
        ChaCha8Rng::seed_from_u64(seed).random::<f64>() < 0.9 / (1.0 + d as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip_and_foreign_ids_are_refused() {
        for p in Toy::points() {
            assert_eq!(
                Toy::default().task_from_id(&Toy::default().task_id(&p)),
                Some(p)
            );
        }
        for bad in ["p4", "p44", "q00", "p0", ""] {
            assert_eq!(Toy::default().task_from_id(bad), None, "{bad}");
        }
    }
}

//! The registry of domains: every domain the commands run, as data plus a few small optional
//! capabilities.
//!
//! A domain is a crate implementing [`adl_domain::Domain`] plus one entry here: a unit type
//! implementing [`Registered`] (its [`Defaults`], how to build the domain from its directory of
//! files, how to split and describe its task ids, the shifts of its world it knows, the optional
//! hooks it has), named once in the list of the `registry!` call below. The command line, the
//! figure and the Python package find it by name; Algorithm 1, the model and the planner do not
//! change for it.
//!
//! # One trait and one visitor
//! [`Registered`] is typed (its domain is an associated type), so a command's body is plain
//! generic code over `R: Registered`, written once in the command's own file. What the type
//! system needs on top is one way from a name to that code: [`WithDomain`] is a command body
//! as a value (`run<R: Registered>(self, entry: &R)`), and [`with`] runs it on the entry a name
//! selects. `with`, [`each`] and [`all`] are generated from the one list of entries, so they cannot
//! disagree. (An object-safe trait instead would need a method per command here, and the command
//! bodies with it; a closure cannot be generic over `R`.)
//!
//! # Optional hooks
//! A capability only some domains have (block insertion's simulator report and rollout
//! benchmark) is a value of a type its command defines (`sim_hooks::SimReportHook<D>`); an
//! entry lists the ones it has in [`Registered::hooks`], and the command finds its own by type
//! ([`hook`]). The registry's signatures name no domain crate's type, so a new kind of hook adds
//! nothing here.

use std::any::Any;
use std::path::Path;

use adl_data::model::SplitBy;
use adl_domain::Domain;
use adl_eval::figure::ChartKind;
use anyhow::{Context, Result, anyhow, bail};
use serde::Serialize;
use serde_json::{Value, json};

use crate::scenes::{load_parts, load_scenes};
use crate::sim_hooks;

/// A domain's defaults: where its files are, how Algorithm 1 samples it, how its model is
/// validated and how its figure looks.
#[derive(Clone, Debug, Serialize)]
pub struct Defaults {
    /// The domain's name (`--domain`; `Domain::name`, recorded in data sets and models).
    pub name: &'static str,
    /// Its name in a figure's title.
    pub title: &'static str,
    /// One line on what it is, for `--help`.
    pub about: &'static str,
    /// The directory of its environment files (`--scenes`).
    pub scenes: &'static str,
    /// What those files are, for messages (`scene files`, `part files`).
    pub scene_files: &'static str,
    /// gen-data's output directory.
    pub data: &'static str,
    /// The committed model directory the commands use.
    pub model: &'static str,
    /// The figure's output directory.
    pub figure_out: &'static str,
    /// Algorithm 1's test tasks m (`None`: the whole ground set).
    pub m: Option<usize>,
    /// Algorithm 1's training tasks n (`None`: the whole ground set).
    pub n: Option<usize>,
    /// Executions per (skill, test task) pair.
    pub trials: u32,
    /// How training holds validation pairs out.
    pub split: SplitBy,
    /// Fraction of the test tasks training holds out (`train --held-out-test-tasks`): where a
    /// plan's tasks are new (a continuous task distribution) a share, so the spread is fitted
    /// on new tasks; where gen-data's test tasks are the whole ground set, none.
    pub held_out_test_tasks: f64,
    /// The figure.
    pub figure: FigureDefaults,
}

/// A domain's figure: its settings, and those of `--quick`. (The settings every domain shares,
/// costs, policies, the oracle's rollouts and the seed, are `figure::config`'s.)
#[derive(Clone, Debug, Serialize)]
pub struct FigureDefaults {
    /// How the points are drawn.
    pub chart: ChartKind,
    /// Numbers of pre-trained skills.
    pub levels: &'static [usize],
    /// Task sequences averaged per point.
    pub sequences: usize,
    /// Tasks per sequence.
    pub tasks: usize,
    /// `--quick`: a smoke run.
    pub quick: QuickRun,
}

/// The settings of `figure --quick` (a smoke run for tests), which override the request's.
#[derive(Clone, Debug, Serialize)]
pub struct QuickRun {
    /// Numbers of pre-trained skills.
    pub levels: &'static [usize],
    /// Task sequences averaged per point.
    pub sequences: usize,
    /// Tasks per sequence.
    pub tasks: usize,
    /// Rollouts per (skill, task) pair measuring the oracle's rates.
    pub oracle_rollouts: usize,
}

/// An optional capability of a domain: a value of a type that the command using it defines
/// (e.g. `sim_hooks::SimReportHook<D>`), found by that type ([`hook`]).
pub type Hook = dyn Any + Send + Sync;

/// A domain known to the registry: its type, its defaults, how to build it from files and the
/// few things about it that only its entry knows.
pub trait Registered: Sync + 'static {
    /// The domain.
    type D: Domain + 'static;
    /// Its defaults.
    const DEFAULTS: &'static Defaults;
    /// Its defaults.
    fn defaults(&self) -> &'static Defaults {
        Self::DEFAULTS
    }
    /// The domain built from its directory of files, with its configuration as data sets record
    /// it (the files' content included, so a data set says what produced it).
    fn load(&self, dir: &Path) -> Result<(Self::D, Value)>;
    /// A comma-separated list of task ids, split into ids (default: at every comma).
    fn split_ids(&self, text: &str) -> Vec<String> {
        text.split(',')
            .map(str::trim)
            .filter(|p| !p.is_empty())
            .map(String::from)
            .collect()
    }
    /// What a task id of this domain looks like, for the error naming a bad one.
    fn id_form(&self, domain: &Self::D) -> String;
    /// The world changed from the one that trained the model: each `key` set to its `value`
    /// (the parsed pairs of an `adl_domain::Shift`; default: no shift is known).
    fn shift(&self, _domain: &mut Self::D, pairs: &[(String, f64)]) -> Result<()> {
        match pairs.first() {
            Some((key, _)) => bail!("the {} domain knows no shift {key:?}", Self::DEFAULTS.name),
            None => Ok(()),
        }
    }
    /// The optional hooks the domain has (default: none).
    fn hooks(&self) -> &'static [&'static Hook] {
        &[]
    }
}

/// The hook of type `H` that `entry` has, if it has one.
pub fn hook<H: Any, R: Registered>(entry: &R) -> Option<&'static H> {
    entry.hooks().iter().find_map(|h| h.downcast_ref::<H>())
}

/// A command's body generic over the domain, run by [`with`] on the entry a name selects (or by
/// [`each`] on every entry).
pub trait WithDomain {
    /// What the body gives.
    type Out;
    /// Run the body on `entry`.
    fn run<R: Registered>(self, entry: &R) -> Result<Self::Out>;
}

/// Block insertion in the rapier simulator, scenes in `scenes/`.
pub struct BlockInsertionEntry;

/// The defaults of block insertion.
pub static BLOCK_INSERTION: Defaults = Defaults {
    name: "block-insertion",
    title: "Block insertion",
    about: "block insertion in the rapier simulator (scenes in scenes/)",
    scenes: "scenes",
    scene_files: "scene files",
    data: "out/gen-data",
    model: "models/precond",
    figure_out: "out/figure",
    // 64 slot positions per skill trace each skill's transfer basin; the distribution is
    // continuous, so every skill is new: 96 skills cover the walls at many distances and leave
    // 19 unseen skills for a validation split by skill (README of adl-data).
    m: Some(64),
    n: Some(96),
    trials: 10,
    split: SplitBy::Skill,
    held_out_test_tasks: adl_data::model::DEFAULT_HELD_OUT_TEST_TASKS,
    figure: FigureDefaults {
        chart: ChartKind::Lines,
        levels: &[0, 2, 4, 6, 8, 10],
        sequences: 60,
        tasks: 20,
        quick: QuickRun {
            levels: &[0, 3],
            sequences: 2,
            tasks: 6,
            oracle_rollouts: 4,
        },
    },
};

/// Block insertion's optional hooks: the simulator report and the rollout benchmark.
static BLOCK_INSERTION_HOOKS: [&Hook; 2] = [
    &sim_hooks::BLOCK_INSERTION_REPORT,
    &sim_hooks::BLOCK_INSERTION_BENCH,
];

impl Registered for BlockInsertionEntry {
    type D = adl_sim::BlockInsertion;
    const DEFAULTS: &'static Defaults = &BLOCK_INSERTION;

    fn load(&self, dir: &Path) -> Result<(adl_sim::BlockInsertion, Value)> {
        let scenes = load_scenes(dir)?;
        let domain = adl_sim::BlockInsertion::new(scenes)
            .context("cannot build the block-insertion domain")?;
        let config = json!({
            "scenes": domain.scenes(),
            "sim": domain.sim,
            "task": domain.task,
            "learn": domain.learn,
        });
        Ok((domain, config))
    }

    /// An id `<scene>@<x>,<z>` holds a comma itself: a part without `@` continues the previous
    /// id.
    fn split_ids(&self, text: &str) -> Vec<String> {
        let mut ids: Vec<String> = Vec::new();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            match ids.last_mut() {
                Some(last) if !part.contains('@') => {
                    last.push(',');
                    last.push_str(part);
                }
                _ => ids.push(part.to_string()),
            }
        }
        ids
    }

    fn id_form(&self, domain: &adl_sim::BlockInsertion) -> String {
        let scenes: Vec<&str> = domain.scenes().iter().map(|s| s.name.as_str()).collect();
        format!(
            "<scene>@<x>,<z> (metres, 4 decimals) with a scene of {} and a slot that fits on its board",
            scenes.join(", ")
        )
    }

    /// `noise`: the slot-estimate noise per horizontal axis, m (default 0.003); `friction`: the
    /// friction coefficient of every contact (default 0.3).
    fn shift(&self, domain: &mut adl_sim::BlockInsertion, pairs: &[(String, f64)]) -> Result<()> {
        for (key, value) in pairs {
            match key.as_str() {
                "noise" => domain.task.noise_sigma = *value,
                "friction" => domain.sim.friction = *value,
                _ => bail!("unknown shift {key:?} (block-insertion knows noise and friction)"),
            }
        }
        Ok(())
    }

    fn hooks(&self) -> &'static [&'static Hook] {
        &BLOCK_INSERTION_HOOKS
    }
}

/// Lego stacking in the coverage simulation, parts in `scenes/lego/`.
pub struct LegoEntry;

/// The defaults of Lego stacking: the paper's 150 tasks, its 10 sets of 10 tasks with an empty
/// library.
pub static LEGO: Defaults = Defaults {
    name: "lego",
    title: "Lego",
    about: "Lego stacking in the coverage simulation (parts in scenes/lego/)",
    scenes: "scenes/lego",
    scene_files: "part files",
    data: "out/gen-data-lego",
    model: "models/precond-lego",
    figure_out: "out/figure-lego",
    m: None,
    n: None,
    trials: 10,
    split: SplitBy::Family,
    // Every part image is one of gen-data's test tasks: a plan's tasks are never new.
    held_out_test_tasks: 0.0,
    figure: FigureDefaults {
        chart: ChartKind::Bars,
        levels: &[0],
        sequences: 10,
        tasks: 10,
        quick: QuickRun {
            levels: &[0],
            sequences: 2,
            tasks: 5,
            oracle_rollouts: 4,
        },
    },
};

impl Registered for LegoEntry {
    type D = adl_lego::Lego;
    const DEFAULTS: &'static Defaults = &LEGO;

    fn load(&self, dir: &Path) -> Result<(adl_lego::Lego, Value)> {
        let parts = load_parts(dir)?;
        let domain = adl_lego::Lego::new(parts)
            .with_context(|| format!("cannot build the Lego domain from {}", dir.display()))?;
        let config = json!({
            "parts": domain.parts(),
            "lego": domain.config,
        });
        Ok((domain, config))
    }

    /// `noise`: the tap position noise per axis, m (default 0.002).
    fn shift(&self, domain: &mut adl_lego::Lego, pairs: &[(String, f64)]) -> Result<()> {
        for (key, value) in pairs {
            match key.as_str() {
                "noise" => domain.config.tap.tap_noise_m = *value,
                _ => bail!("unknown shift {key:?} (lego knows noise)"),
            }
        }
        Ok(())
    }

    fn id_form(&self, domain: &adl_lego::Lego) -> String {
        format!(
            "<part>#<image> with a part of {} and an image below {}",
            domain
                .parts()
                .iter()
                .map(|p| p.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            domain.config.images_per_part
        )
    }
}

/// The list of entries, the default first: [`all`], [`with`] and [`each`] are made from it.
macro_rules! registry {
    ($($entry:ident),+ $(,)?) => {
        /// Every domain's defaults, the default first.
        pub fn all() -> &'static [&'static Defaults] {
            static ALL: &[&Defaults] = &[$(<$entry as Registered>::DEFAULTS),+];
            ALL
        }

        /// Run `command` on the domain called `name`; an unknown name is an error listing the
        /// known ones.
        pub fn with<C: WithDomain>(name: &str, command: C) -> Result<C::Out> {
            $(
                if name == <$entry as Registered>::DEFAULTS.name {
                    return command.run(&$entry);
                }
            )+
            Err(unknown_domain(name))
        }

        /// Run `command` on every domain, the default first (the first error stops it).
        pub fn each<C: WithDomain + Clone>(command: C) -> Result<Vec<C::Out>> {
            Ok(vec![$(command.clone().run(&$entry)?),+])
        }
    };
}

registry![BlockInsertionEntry, LegoEntry];

/// The error naming an unknown domain and the known ones.
fn unknown_domain(name: &str) -> anyhow::Error {
    anyhow!(
        "unknown domain {name:?} (expected {})",
        names().join(" or ")
    )
}

/// The names of every domain, the default first.
pub fn names() -> Vec<&'static str> {
    all().iter().map(|d| d.name).collect()
}

/// The default domain's name.
pub fn default_name() -> &'static str {
    all()[0].name
}

/// The defaults of the domain called `name`; an unknown name is an error listing the known
/// ones.
pub fn get(name: &str) -> Result<&'static Defaults> {
    all()
        .iter()
        .copied()
        .find(|d| d.name == name)
        .ok_or_else(|| unknown_domain(name))
}

/// `[default: <first>; <other>: <value>, ...]` of a default that differs between domains, for
/// `--help` (values equal to the first domain's are left out).
pub fn per_domain_default(value: impl Fn(&Defaults) -> String) -> String {
    let first = value(all()[0]);
    let others: Vec<String> = all()[1..]
        .iter()
        .map(|d| (d.name, value(d)))
        .filter(|(_, v)| *v != first)
        .map(|(n, v)| format!("{n}: {v}"))
        .collect();
    if others.is_empty() {
        format!("[default: {first}]")
    } else {
        format!("[default: {first}; {}]", others.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The name and the feature names of the domain an entry builds from its committed files.
    #[derive(Clone)]
    struct Built;

    impl WithDomain for Built {
        type Out = (&'static str, String, usize);
        fn run<R: Registered>(self, entry: &R) -> Result<Self::Out> {
            let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
            let (domain, _) = entry.load(&root.join(entry.defaults().scenes))?;
            Ok((
                entry.defaults().name,
                domain.name().to_string(),
                domain.feature_names().len(),
            ))
        }
    }

    #[test]
    fn every_domain_is_found_by_name_and_an_unknown_one_is_a_one_line_error() {
        for name in names() {
            assert_eq!(get(name).unwrap().name, name);
            assert_eq!(
                with(name, Built).unwrap().0,
                name,
                "with() runs the named entry"
            );
        }
        let e = format!("{:#}", get("chess").err().unwrap());
        assert_eq!(
            e,
            "unknown domain \"chess\" (expected block-insertion or lego)"
        );
        assert_eq!(format!("{:#}", with("chess", Built).err().unwrap()), e);
        assert_eq!(default_name(), "block-insertion");
        assert_eq!(
            per_domain_default(|d| d.model.to_string()),
            "[default: models/precond; lego: models/precond-lego]"
        );
        assert_eq!(
            per_domain_default(|d| d.trials.to_string()),
            "[default: 10]"
        );
    }

    #[test]
    fn block_insertion_ids_keep_their_comma_and_lego_ids_split_at_every_comma() {
        assert_eq!(
            BlockInsertionEntry.split_ids("env2@0.0734,-0.0412, env1@-0.0300,0.0250"),
            ["env2@0.0734,-0.0412", "env1@-0.0300,0.0250"]
        );
        assert_eq!(
            LegoEntry.split_ids("l-6x6#3,plate-4x4#1,"),
            ["l-6x6#3", "plate-4x4#1"]
        );
    }

    #[test]
    fn the_committed_files_load_for_every_domain_and_name_it() {
        let built = each(Built).unwrap();
        assert_eq!(built.len(), all().len());
        for (entry, domain, features) in built {
            assert_eq!(entry, domain, "Domain::name is the registry's name");
            assert!(features > 0, "{entry}");
        }
    }

    #[test]
    fn a_shift_sets_what_it_names_and_an_unknown_key_is_an_error_naming_it() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let (mut bi, _) = BlockInsertionEntry.load(&root.join("scenes")).unwrap();
        let shift: adl_domain::Shift = "noise=0.0045,friction=0.6".parse().unwrap();
        BlockInsertionEntry.shift(&mut bi, shift.pairs()).unwrap();
        assert_eq!((bi.task.noise_sigma, bi.sim.friction), (0.0045, 0.6));
        let wind: adl_domain::Shift = "wind=1".parse().unwrap();
        assert_eq!(
            BlockInsertionEntry
                .shift(&mut bi, wind.pairs())
                .unwrap_err()
                .to_string(),
            "unknown shift \"wind\" (block-insertion knows noise and friction)"
        );
        let (mut lego, _) = LegoEntry.load(&root.join("scenes/lego")).unwrap();
        let noise: adl_domain::Shift = "noise=0.004".parse().unwrap();
        LegoEntry.shift(&mut lego, noise.pairs()).unwrap();
        assert_eq!(lego.config.tap.tap_noise_m, 0.004);
    }

    #[test]
    fn only_block_insertion_has_the_simulator_hooks() {
        use sim_hooks::{BenchSimHook, SimReportHook};
        assert!(hook::<SimReportHook<adl_sim::BlockInsertion>, _>(&BlockInsertionEntry).is_some());
        assert!(hook::<BenchSimHook<adl_sim::BlockInsertion>, _>(&BlockInsertionEntry).is_some());
        assert!(hook::<SimReportHook<adl_lego::Lego>, _>(&LegoEntry).is_none());
        assert!(hook::<BenchSimHook<adl_lego::Lego>, _>(&LegoEntry).is_none());
    }
}

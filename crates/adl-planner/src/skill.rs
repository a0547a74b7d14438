//! Which skill an act uses, as a type: a skill of the robot's pretrained library, or the skill
//! learned on a task of the sequence. Every layer (the problem, a plan's decisions, a session,
//! the evaluation's executor and its trace) passes a [`SkillRef`]; text is made only where text
//! is written, by [`SkillRef::name`]: `pretrained:<library skill>` for a named library skill,
//! `pretrained` for the library of a problem file (known only by its best success `rho_pre`),
//! and the id of the task a learned skill was learned on.

use serde::{Deserialize, Serialize};

/// The word that names the pretrained library in text (`"skill": "pretrained"`, or
/// `"pretrained:<name>"` for one of its skills by name).
pub const PRETRAINED: &str = "pretrained";

/// The skill an act uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SkillRef {
    /// A skill of the robot's pretrained library: `Some(l)`, its l-th skill (in the order of
    /// the library the tables were made from); `None` when the problem does not say which (a
    /// problem file gives only the library's best success on each task, `rho_pre`).
    Pretrained(Option<usize>),
    /// The skill learned on task `j` (0-based, in the order of the tasks of the problem,
    /// session or sequence it belongs to).
    Learned(usize),
}

impl SkillRef {
    /// The skill's name in text: `pretrained:<name>` when `library_name(l)` names library skill
    /// l, bare `pretrained` for a library skill without a name (or not known), and
    /// `task_id(j)` for the skill learned on task j.
    pub fn name<'a>(
        self,
        library_name: impl FnOnce(usize) -> Option<&'a str>,
        task_id: impl FnOnce(usize) -> &'a str,
    ) -> String {
        match self {
            SkillRef::Pretrained(l) => match l.and_then(library_name) {
                Some(name) => format!("{PRETRAINED}:{name}"),
                None => PRETRAINED.to_string(),
            },
            SkillRef::Learned(j) => task_id(j).to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_skill_is_named_by_its_library_name_or_its_task() {
        let library = ["env1@0.0100,0.0200".to_string()];
        let tasks = ["a", "b"];
        let lib = |l: usize| library.get(l).map(String::as_str);
        let task = |j: usize| tasks[j];
        assert_eq!(
            SkillRef::Pretrained(Some(0)).name(lib, task),
            "pretrained:env1@0.0100,0.0200"
        );
        assert_eq!(SkillRef::Pretrained(None).name(lib, task), "pretrained");
        assert_eq!(SkillRef::Pretrained(Some(3)).name(lib, task), "pretrained");
        assert_eq!(SkillRef::Learned(1).name(lib, task), "b");
    }
}

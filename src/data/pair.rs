//! The benchmark's two environments, four tasks and the eight env × task pairs,
//! with the official spellings used on the command line and in EAI files.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A symbolic environment of the benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Env {
    #[serde(rename = "virtualhome")]
    VirtualHome,
    Behavior,
}

/// One of the four EAI modules.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    GoalInterpretation,
    SubgoalDecomposition,
    ActionSequencing,
    TransitionModeling,
}

/// An environment and a task: the unit that has one instance set and one metric set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Pair {
    pub env: Env,
    pub task: Task,
}

impl Env {
    pub const ALL: [Env; 2] = [Env::VirtualHome, Env::Behavior];

    /// The official name (`virtualhome`, `behavior`).
    pub fn name(self) -> &'static str {
        match self {
            Env::VirtualHome => "virtualhome",
            Env::Behavior => "behavior",
        }
    }
}

impl Task {
    pub const ALL: [Task; 4] = [
        Task::GoalInterpretation,
        Task::SubgoalDecomposition,
        Task::ActionSequencing,
        Task::TransitionModeling,
    ];

    /// The official name (`goal_interpretation`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Task::GoalInterpretation => "goal_interpretation",
            Task::SubgoalDecomposition => "subgoal_decomposition",
            Task::ActionSequencing => "action_sequencing",
            Task::TransitionModeling => "transition_modeling",
        }
    }

    /// A short human label for tables and headers.
    pub fn label(self) -> &'static str {
        match self {
            Task::GoalInterpretation => "goal interpretation",
            Task::SubgoalDecomposition => "subgoal decomposition",
            Task::ActionSequencing => "action sequencing",
            Task::TransitionModeling => "transition modeling",
        }
    }
}

impl Pair {
    pub fn new(env: Env, task: Task) -> Self {
        Pair { env, task }
    }

    /// All eight pairs, VirtualHome first, tasks in the official order.
    pub fn all() -> impl Iterator<Item = Pair> {
        Env::ALL
            .into_iter()
            .flat_map(|env| Task::ALL.into_iter().map(move |task| Pair { env, task }))
    }

    /// The stem of the official submission file: `<env>_<task>`.
    pub fn file_stem(self) -> String {
        format!("{}_{}", self.env.name(), self.task.name())
    }
}

impl fmt::Display for Env {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for Pair {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.env, self.task)
    }
}

/// A name that is not one of the official spellings.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {kind} `{given}`; expected one of: {expected}")]
pub struct UnknownName {
    pub kind: &'static str,
    pub given: String,
    pub expected: String,
}

/// The one of `all` whose official name is `given`.
fn by_name<T: Copy, const N: usize>(
    all: [T; N],
    name: fn(T) -> &'static str,
    kind: &'static str,
    given: &str,
) -> Result<T, UnknownName> {
    all.into_iter()
        .find(|x| name(*x) == given)
        .ok_or_else(|| UnknownName {
            kind,
            given: given.to_string(),
            expected: all.map(name).join(", "),
        })
}

impl FromStr for Env {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        by_name(Env::ALL, Env::name, "environment", s)
    }
}

impl FromStr for Task {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        by_name(Task::ALL, Task::name, "task", s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for pair in Pair::all() {
            assert_eq!(pair.env.name().parse::<Env>().unwrap(), pair.env);
            assert_eq!(pair.task.name().parse::<Task>().unwrap(), pair.task);
        }
        assert_eq!(Pair::all().count(), 8);
    }

    #[test]
    fn unknown_names_list_the_choices() {
        let err = "vh".parse::<Env>().unwrap_err();
        assert_eq!(
            err.to_string(),
            "unknown environment `vh`; expected one of: virtualhome, behavior"
        );
        let err = "goals".parse::<Task>().unwrap_err();
        assert!(
            err.to_string()
                .contains("goal_interpretation, subgoal_decomposition")
        );
    }

    #[test]
    fn serde_uses_official_names() {
        let json =
            serde_json::to_string(&Pair::new(Env::VirtualHome, Task::ActionSequencing)).unwrap();
        assert_eq!(json, r#"{"env":"virtualhome","task":"action_sequencing"}"#);
    }
}

//! The variables a template gets, per env × task pair: the organizers' names
//! (filled with exactly the text their prompt generators compute) and richer
//! ones for our own templates. [`catalog`] documents each pair's set;
//! [`Variables`] computes them per instance from the typed data.

mod behavior;
pub(crate) use behavior::without_identity_facts;
pub(crate) use virtualhome::objects_json;
mod bh_organizers;
mod virtualhome;

use crate::data::{DataError, EaiData, Env, Instance, Pair, Task, VhScene};
use std::collections::HashMap;

/// Variable name → value for one instance.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Vars {
    map: HashMap<String, String>,
    /// Variables without a value, and why (an instance known only as a prompt).
    unavailable: HashMap<String, String>,
}

impl Vars {
    pub fn get(&self, name: &str) -> Option<&str> {
        self.map.get(name).map(String::as_str)
    }

    pub fn set(&mut self, name: &str, value: String) {
        self.map.insert(name.to_string(), value);
    }

    /// Records that `name` has no value for this instance, and why.
    pub fn mark_unavailable(&mut self, name: &str, why: &str) {
        self.unavailable.insert(name.to_string(), why.to_string());
    }

    /// Why `name` has no value, where that is known.
    pub fn unavailable(&self, name: &str) -> Option<&str> {
        self.unavailable.get(name).map(String::as_str)
    }

    /// Names with a value, sorted.
    pub fn names(&self) -> Vec<&str> {
        let mut v: Vec<&str> = self.map.keys().map(String::as_str).collect();
        v.sort_unstable();
        v
    }
}

/// One documented variable of a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VarSpec {
    pub name: &'static str,
    /// Whether the organizers' template uses it (their name, their text).
    pub official: bool,
    pub description: &'static str,
}

const fn v(name: &'static str, official: bool, description: &'static str) -> VarSpec {
    VarSpec {
        name,
        official,
        description,
    }
}

const COMMON: [VarSpec; 2] = [
    v(
        "task_name",
        false,
        "the task category (VirtualHome) or activity name (BEHAVIOR)",
    ),
    v(
        "instruction",
        false,
        "the natural-language description (VirtualHome) or goal instruction (BEHAVIOR)",
    ),
];

const VH_GI: &[VarSpec] = &[
    v(
        "object_in_scene",
        true,
        "relevant objects: `name, initial states: [...], possible states: [...]` per line",
    ),
    v(
        "goal_str",
        true,
        "`Goal name: …` and `Goal description: …` lines",
    ),
    v(
        "relation_types",
        true,
        "str() of the relation-type dict (name → meaning)",
    ),
    v(
        "action_space",
        true,
        "str() of the action dict (name → meaning)",
    ),
    v(
        "rel_obj_pairs",
        true,
        "str() of relation → set of object names that can be its target",
    ),
    v(
        "relevant_objects_json",
        false,
        "JSON list of {name, initial_states, possible_states} of the relevant objects, by name (the prompt shows no ids)",
    ),
    v(
        "relation_table",
        false,
        "markdown table `| relation | meaning | allowed targets |`",
    ),
    v(
        "action_table",
        false,
        "markdown table `| action | meaning |`",
    ),
];

const VH_SD: &[VarSpec] = &[
    v(
        "relevant_objects",
        true,
        "`| name.id | category | [properties] |` per relevant object, or `None`",
    ),
    v(
        "initial_states",
        true,
        "initial state predicates that change, one per line, or `None`",
    ),
    v(
        "final_states",
        true,
        "goal state predicates, one per line, or `None`",
    ),
    v(
        "final_actions",
        true,
        "action goals, one per line (`A or B`), or `None`",
    ),
    v(
        "necessity",
        true,
        "`Yes` when there are action goals, else `No`",
    ),
];

const VH_AS: &[VarSpec] = &[
    v(
        "object_in_scene",
        true,
        "`Objects in the scene:` then `name, id: N, properties: [...]` per line",
    ),
    v(
        "cur_change",
        true,
        "the nodes and edges of the initial state that the task changes",
    ),
    v("node_goals", true, "`name is STATE` per line"),
    v("edge_goals", true, "`name is RELATION to name` per line"),
    v(
        "action_goals",
        true,
        "the required actions, or `There is no action requirement.`",
    ),
    v(
        "relevant_objects_json",
        false,
        "JSON list of {id, name, properties, initial_states} of the relevant objects",
    ),
];

/// Transition modeling's own variables, the same in both environments.
const TM_ACTION_NAMES: VarSpec = v(
    "action_names",
    false,
    "the names of the actions to define, comma separated",
);
const TM_GOLD_ACTIONS: VarSpec = v(
    "gold_action_definitions",
    false,
    "full definitions of the reference actions the instance needs",
);
const TM_DOMAIN_PREDICATES: VarSpec = v(
    "domain_predicates",
    false,
    "the `(:predicates …)` block of the domain",
);

const VH_TM: &[VarSpec] = &[
    v("problem_file", true, "the PDDL problem of the instance"),
    v(
        "action_handlers",
        true,
        "empty `(:action …)` skeletons of the actions to define",
    ),
    TM_ACTION_NAMES,
    TM_GOLD_ACTIONS,
    TM_DOMAIN_PREDICATES,
];

const BH_GI: &[VarSpec] = &[
    v(
        "object_in_scene",
        true,
        "`object: [possible states]` per line",
    ),
    v(
        "all_initial_states",
        true,
        "str() of each initial literal, one per line",
    ),
    v(
        "instructions_str",
        true,
        "json.dumps of {Task Name, Goal Instructions}, indent 4",
    ),
    v(
        "initial_states_bddl",
        false,
        "initial literals in BDDL syntax `(pred a b)`, one per line",
    ),
    v(
        "relevant_objects_json",
        false,
        "JSON list of {name, possible_states}",
    ),
];

const BH_SD: &[VarSpec] = &[
    v(
        "relevant_objects",
        true,
        "`{'name': …, 'category': …}` per object, TL names, from the BDDL problem and the name mapping",
    ),
    v(
        "initial_states",
        true,
        "initial states as TL expressions `pred(a, b)`, from the BDDL problem and the name mapping",
    ),
    v(
        "goal_states",
        true,
        "goal states as TL expressions, from the BDDL problem and the name mapping",
    ),
];

const BH_AS: &[VarSpec] = &[
    v(
        "init_state",
        true,
        "initial literals as Python lists, iGibson names, from the BDDL problem and the name mapping",
    ),
    v(
        "target_state",
        true,
        "goal terms as Python lists, iGibson names, from the BDDL problem and the name mapping",
    ),
    v(
        "obj_list",
        true,
        "`{'name': …, 'category': …}` per interactable object, from the BDDL problem and the name mapping",
    ),
];

/// The BDDL views of BEHAVIOR subgoal decomposition and action sequencing.
const BH_BDDL: &[VarSpec] = &[
    v(
        "bddl_objects",
        false,
        "`name - category` per object of the BDDL problem",
    ),
    v(
        "bddl_initial",
        false,
        "the BDDL :init literals, one per line",
    ),
    v("bddl_goal", false, "the BDDL :goal section, verbatim"),
];

/// The PDDL scaffold's drafts, for both action-sequencing pairs: listed
/// here, computed by the caller's [`Drafts`].
const SCAFFOLD: &[VarSpec] = &[
    v(
        "scaffold_domain",
        false,
        "the PDDL scaffold's draft domain (ours, assets/pddl/)",
    ),
    v(
        "scaffold_problem",
        false,
        "the PDDL scaffold's draft problem of the instance (objects, init, goal)",
    ),
    v(
        "scaffold_notes",
        false,
        "what the draft problem could not express, one per line, or `None`",
    ),
];

/// The names of the scaffold's variables.
pub(crate) fn scaffold_names() -> impl Iterator<Item = &'static str> {
    SCAFFOLD.iter().map(|s| s.name)
}

const BH_TM: &[VarSpec] = &[
    v(
        "problem_file",
        true,
        "the PDDL problem, without the `same_obj` identity facts (as the package's prompts show it)",
    ),
    v(
        "problem_file_full",
        false,
        "the PDDL problem as problem_pddl.json has it, identity facts included",
    ),
    v(
        "action_handler",
        true,
        "empty `(:action …)` skeletons of the actions to define",
    ),
    TM_ACTION_NAMES,
    TM_GOLD_ACTIONS,
    TM_DOMAIN_PREDICATES,
];

/// The variables of `pair`: the common ones, then the pair's own.
pub fn catalog(pair: Pair) -> Vec<VarSpec> {
    let own = match (pair.env, pair.task) {
        (Env::VirtualHome, Task::GoalInterpretation) => VH_GI,
        (Env::VirtualHome, Task::SubgoalDecomposition) => VH_SD,
        (Env::VirtualHome, Task::ActionSequencing) => VH_AS,
        (Env::VirtualHome, Task::TransitionModeling) => VH_TM,
        (Env::Behavior, Task::GoalInterpretation) => BH_GI,
        (Env::Behavior, Task::SubgoalDecomposition) => BH_SD,
        (Env::Behavior, Task::ActionSequencing) => BH_AS,
        (Env::Behavior, Task::TransitionModeling) => BH_TM,
    };
    let shared: &[&[VarSpec]] = match (pair.env, pair.task) {
        (Env::VirtualHome, Task::ActionSequencing) => &[SCAFFOLD],
        (Env::Behavior, Task::SubgoalDecomposition) => &[BH_BDDL],
        (Env::Behavior, Task::ActionSequencing) => &[BH_BDDL, SCAFFOLD],
        _ => &[],
    };
    COMMON
        .iter()
        .chain(own)
        .chain(shared.iter().copied().flatten())
        .copied()
        .collect()
}

/// The names of [`catalog`].
pub fn names(pair: Pair) -> Vec<&'static str> {
    catalog(pair).iter().map(|s| s.name).collect()
}

/// Computes the variables of one pair's instances; shared files are read once.
pub struct Variables<'a> {
    data: &'a EaiData,
    pair: Pair,
    shared: Shared,
    drafts: Option<&'a dyn Drafts>,
}

/// The PDDL scaffold's draft of one action-sequencing instance, as its three
/// variables hold it.
pub struct DraftText {
    pub domain: String,
    pub problem: String,
    /// What the draft could not express, one line each.
    pub notes: Vec<String>,
}

/// What computes the scaffold's drafts. The template layer lists their
/// variables but knows nothing of the scaffold: the run layer hands its
/// drafter in (`run::vars`) through [`Variables::with_drafts`].
pub trait Drafts: Sync {
    /// The draft of a VirtualHome instance, from the scene the other
    /// variables were computed from.
    fn virtualhome(&self, inst: &Instance, scene: &VhScene) -> Result<DraftText, String>;
    /// The draft of a BEHAVIOR instance.
    fn behavior(&self, inst: &Instance) -> Result<DraftText, String>;
}

enum Shared {
    /// Boxed: its tables are much larger than BEHAVIOR's.
    VirtualHome(Box<virtualhome::Shared>),
    Behavior(behavior::Shared),
}

impl<'a> Variables<'a> {
    pub fn new(data: &'a EaiData, pair: Pair) -> Result<Self, DataError> {
        let shared = match pair.env {
            Env::VirtualHome => {
                Shared::VirtualHome(Box::new(virtualhome::Shared::load(data, pair.task)?))
            }
            Env::Behavior => Shared::Behavior(behavior::Shared::load(data, pair.task)?),
        };
        Ok(Variables {
            data,
            pair,
            shared,
            drafts: None,
        })
    }

    /// The same, with the scaffold's variables computed by `drafts`;
    /// without it they are unavailable.
    pub fn with_drafts(self, drafts: &'a dyn Drafts) -> Self {
        Variables {
            drafts: Some(drafts),
            ..self
        }
    }

    pub fn pair(&self) -> Pair {
        self.pair
    }

    /// Every variable of [`catalog`] for `inst`.
    pub fn compute(&self, inst: &Instance) -> Result<Vars, DataError> {
        let mut vars = Vars::default();
        vars.set("task_name", inst.task_name.clone());
        vars.set("instruction", inst.instruction.clone());
        match &self.shared {
            Shared::VirtualHome(s) => s.fill(self.data, self.drafts, inst, &mut vars)?,
            Shared::Behavior(s) => s.fill(self.data, self.drafts, inst, &mut vars)?,
        }
        Ok(vars)
    }
}

/// The scaffold variables of an action-sequencing instance: the draft
/// `drafts` computes (its error placed by `place`), or, without a drafter,
/// each marked unavailable.
fn fill_scaffold(
    drafts: Option<&dyn Drafts>,
    draft: impl FnOnce(&dyn Drafts) -> Result<DraftText, String>,
    place: impl FnOnce(String) -> DataError,
    vars: &mut Vars,
) -> Result<(), DataError> {
    let Some(drafts) = drafts else {
        for name in scaffold_names() {
            vars.mark_unavailable(
                name,
                "the scaffold's drafts are computed where runs and prompts are made (run::vars)",
            );
        }
        return Ok(());
    };
    let draft = draft(drafts).map_err(place)?;
    vars.set("scaffold_domain", draft.domain);
    vars.set("scaffold_problem", draft.problem);
    vars.set(
        "scaffold_notes",
        if draft.notes.is_empty() {
            "None".into()
        } else {
            draft.notes.join("\n")
        },
    );
    Ok(())
}

/// The `(:predicates …)` block of a domain text (balanced parentheses), or the whole text.
pub(crate) fn predicates_block(domain: &str) -> String {
    section(domain, "(:predicates")
        .unwrap_or(domain)
        .to_string()
}

/// The balanced-parentheses section of `text` that starts at the first
/// `opening` (to the end of the text if it never closes); `None` without one.
fn section<'t>(text: &'t str, opening: &str) -> Option<&'t str> {
    let start = text.find(opening)?;
    let mut depth = 0usize;
    for (i, c) in text[start..].char_indices() {
        match c {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return Some(&text[start..start + i + 1]);
                }
            }
            _ => {}
        }
    }
    Some(&text[start..])
}

/// A definition as the domain writes it.
pub(crate) fn definition_text(a: &crate::data::ActionDefinition) -> String {
    format!(
        "(:action {}\n  :parameters {}\n  :precondition {}\n  :effect {}\n)\n",
        a.action_name, a.action_parameters, a.action_preconditions, a.action_effects
    )
}

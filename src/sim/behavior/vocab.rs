//! The symbolic vocabulary both the scene builder and the evolving graph
//! speak: the unary states (`Prop`, behavior_eval's `UnaryStates`), the
//! binary relations (`Rel`), and what the graph needs of an addressable
//! object (`NodeInfo`).

use serde::Serialize;

/// The unary states the evolving graph tracks (`UnaryStates`, in order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
pub enum Prop {
    Cooked,
    Dusty,
    Frozen,
    Open,
    Sliced,
    Soaked,
    Stained,
    ToggledOn,
    Slicer,
    CleaningTool,
}

impl Prop {
    pub const ALL: [Prop; 10] = [
        Prop::Cooked,
        Prop::Dusty,
        Prop::Frozen,
        Prop::Open,
        Prop::Sliced,
        Prop::Soaked,
        Prop::Stained,
        Prop::ToggledOn,
        Prop::Slicer,
        Prop::CleaningTool,
    ];

    /// `state.__name__.lower()`, the name the goal check uses.
    pub fn name(self) -> &'static str {
        match self {
            Prop::Cooked => "cooked",
            Prop::Dusty => "dusty",
            Prop::Frozen => "frozen",
            Prop::Open => "open",
            Prop::Sliced => "sliced",
            Prop::Soaked => "soaked",
            Prop::Stained => "stained",
            Prop::ToggledOn => "toggledon",
            Prop::Slicer => "slicer",
            Prop::CleaningTool => "cleaningtool",
        }
    }

    /// The BDDL predicate setting this state in `:init` (`toggled_on`).
    pub(super) fn from_predicate(p: &str) -> Option<Prop> {
        Some(match p {
            "cooked" => Prop::Cooked,
            "dusty" => Prop::Dusty,
            "frozen" => Prop::Frozen,
            "open" => Prop::Open,
            "sliced" => Prop::Sliced,
            "soaked" => Prop::Soaked,
            "stained" => Prop::Stained,
            "toggled_on" => Prop::ToggledOn,
            _ => return None,
        })
    }

    /// The capitalised state names of `all_objects.json` (`Burnt` is not tracked).
    pub(super) fn from_gi_state(s: &str) -> Option<Prop> {
        Prop::from_predicate(&s.to_lowercase().replace("toggledon", "toggled_on"))
    }
}

/// A binary relation of `:init`, the graph or the tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Rel {
    Inside,
    OnTop,
    OnFloor,
    Under,
    NextTo,
    Touching,
}

impl Rel {
    pub fn from_name(s: &str) -> Option<Rel> {
        Some(match s {
            "inside" => Rel::Inside,
            "ontop" => Rel::OnTop,
            "onfloor" => Rel::OnFloor,
            "under" => Rel::Under,
            "nextto" => Rel::NextTo,
            "touching" => Rel::Touching,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Rel::Inside => "inside",
            Rel::OnTop => "ontop",
            Rel::OnFloor => "onfloor",
            Rel::Under => "under",
            Rel::NextTo => "nextto",
            Rel::Touching => "touching",
        }
    }
}

/// What the graph needs of an addressable object.
#[derive(Debug, Clone)]
pub struct NodeInfo {
    pub name: String,
    pub is_floor: bool,
    pub props: Vec<Prop>,
    pub volume: f64,
}

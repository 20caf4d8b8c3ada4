//! The PDDL scaffold for action sequencing (the study's T16 / T19): a draft
//! domain per environment (ours, in `assets/pddl/`) and a draft problem per
//! instance go to the model, which returns corrected files and a plan; one
//! of two finishing paths turns that into the EAI output:
//! * [`Finish::LlmPddl`]: the model's own `action_plan`;
//! * [`Finish::FastDownward`]: Fast Downward on the corrected files.
//!
//! The plan is validated against the corrected files, converted to EAI
//! actions, then passed through the named post-filters ([`Filter`]), each of
//! which records what it removed. [`finish`] returns the EAI `llm_output` text
//! and a serializable [`ScaffoldResult`] with every intermediate.

mod bh;
pub mod convert;
pub mod reply;
mod vh;

use crate::data::{EaiData, Env, Instance, Pair, Task};
use crate::pddl::ast::{Domain, Problem};
use crate::pddl::check::{Diagnostic, check_domain, check_problem};
use crate::pddl::fast_downward::{FastDownward, FdError, FdPlan, Search};
use crate::pddl::validate::{Validation, validate};
use convert::{ConvertedStep, EaiAction, convert_step, output_text};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::time::Duration;

#[derive(Debug, thiserror::Error)]
pub enum ScaffoldError {
    #[error("{0} is not an action-sequencing instance; the scaffold drafts action sequencing only")]
    WrongPair(String),
    #[error("the scaffold's {file} does not parse: {message} (fix the asset)")]
    Asset { file: &'static str, message: String },
    #[error("{0}")]
    Data(String),
    #[error(transparent)]
    Package(#[from] crate::data::DataError),
}

/// How PDDL object names map to EAI objects.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EaiNames {
    /// `soap_1002` → (`soap`, 1002).
    VirtualHome(BTreeMap<String, (String, u32)>),
    /// `fridge_n_01_1` → `fridge_97` (iGibson name).
    Behavior(BTreeMap<String, String>),
}

/// The draft files of one instance.
#[derive(Debug, Clone, Serialize)]
pub struct Draft {
    pub domain: String,
    pub problem: String,
    pub names: EaiNames,
    /// What the draft could not express (shown with it, never hidden).
    pub notes: Vec<String>,
}

/// Drafts instances of one environment; the package files it needs are read once.
pub struct Drafter<'a> {
    data: &'a EaiData,
    env: Env,
}

impl<'a> Drafter<'a> {
    pub fn new(data: &'a EaiData, env: Env) -> Result<Self, ScaffoldError> {
        Ok(Drafter { data, env })
    }

    /// The draft of an action-sequencing instance of this environment.
    pub fn draft(&self, inst: &Instance) -> Result<Draft, ScaffoldError> {
        if inst.data.pair() != Pair::new(self.env, Task::ActionSequencing) {
            return Err(ScaffoldError::WrongPair(inst.id.to_string()));
        }
        match self.env {
            Env::VirtualHome => {
                let file_id = &inst
                    .data
                    .vh_script()
                    .expect("a VirtualHome instance")
                    .file_id;
                vh::draft(inst, &self.data.vh_scene(file_id)?)
            }
            Env::Behavior => {
                let mut d = bh::draft(inst)?;
                let prompt = inst.official_prompt.as_ref().ok_or_else(|| {
                    ScaffoldError::Data(format!(
                        "{}: the package has no action-sequencing prompt, whose object list names the iGibson objects",
                        inst.id
                    ))
                })?;
                d.names = EaiNames::Behavior(bh::igibson_names(
                    inst,
                    crate::data::behavior_names::prompt_object_names(&prompt.user),
                )?);
                Ok(d)
            }
        }
    }
}

impl Drafter<'_> {
    /// The run/session entry point: drafts `inst`, then [`finish`]es the
    /// model's reply. The EAI `llm_output` is the result's `output`.
    pub fn finish(
        &self,
        inst: &Instance,
        reply_text: &str,
        how: Finish,
        filters: &[Filter],
        planner: Option<&FastDownward>,
        timeout: Duration,
    ) -> Result<ScaffoldResult, ScaffoldError> {
        Ok(finish(
            &self.draft(inst)?,
            reply_text,
            how,
            filters,
            planner,
            timeout,
        ))
    }
}

/// The draft of a VirtualHome instance from its scene, for callers that have it
/// (template variables).
pub fn draft_virtualhome(
    inst: &Instance,
    scene: &crate::data::VhScene,
) -> Result<Draft, ScaffoldError> {
    vh::draft(inst, scene)
}

/// The draft of a BEHAVIOR instance without its iGibson names (template variables).
pub fn draft_behavior_files(inst: &Instance) -> Result<Draft, ScaffoldError> {
    bh::draft(inst)
}

/// The finishing path of a scaffold run; serialized by its name (`fd:astar-hmax`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum Finish {
    LlmPddl,
    FastDownward(Search),
}

impl Finish {
    /// `llm-pddl`, `fd` (A* with h^max), `fd:astar-hmax`, `fd:astar-blind`, `fd:lama-first`.
    pub fn parse(s: &str) -> Option<Finish> {
        match s {
            "llm-pddl" => Some(Finish::LlmPddl),
            "fd" => Some(Finish::FastDownward(Search::default())),
            _ => s
                .strip_prefix("fd:")
                .and_then(Search::parse)
                .map(Finish::FastDownward),
        }
    }

    pub fn name(&self) -> String {
        match self {
            Finish::LlmPddl => "llm-pddl".into(),
            Finish::FastDownward(s) => format!("fd:{}", s.name()),
        }
    }
}

impl From<Finish> for String {
    fn from(f: Finish) -> String {
        f.name()
    }
}

impl TryFrom<String> for Finish {
    type Error = String;
    fn try_from(s: String) -> Result<Finish, String> {
        Finish::parse(&s)
            .ok_or_else(|| format!("unknown scaffold finishing path `{s}` ({FINISH_NAMES})"))
    }
}

/// The finishing-path names, for messages.
pub const FINISH_NAMES: &str = "llm-pddl, fd, fd:astar-hmax, fd:astar-blind, fd:lama-first";

/// A named post-filter on the converted EAI actions; the names are those of
/// the post-processing steps that do the same to a reply (`postprocess`),
/// and the earlier `drop-plugin` / `drop-navigation` are still read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Filter {
    /// Remove every PLUGIN action (VirtualHome: the official grammar check
    /// rejects PLUGIN, and models add it for unplugged defaults they invent).
    #[serde(alias = "drop-plugin")]
    DropPlugin,
    /// Remove NAVIGATE_TO (BEHAVIOR: PDDL needs it, the EAI simulator has no handler).
    #[serde(alias = "drop-navigation")]
    DropNavigation,
}

impl Filter {
    pub const ALL: [Filter; 2] = [Filter::DropPlugin, Filter::DropNavigation];

    pub fn name(self) -> &'static str {
        match self {
            Filter::DropPlugin => "drop_plugin",
            Filter::DropNavigation => "drop_navigation",
        }
    }

    /// A filter by name (`drop_plugin`, or the earlier `drop-plugin`).
    pub fn parse(s: &str) -> Option<Filter> {
        let s = s.replace('-', "_");
        Filter::ALL.into_iter().find(|f| f.name() == s)
    }

    /// The filters a run gets unless it says otherwise: BEHAVIOR drops navigation.
    pub fn defaults(env: Env) -> Vec<Filter> {
        match env {
            Env::Behavior => vec![Filter::DropNavigation],
            Env::VirtualHome => Vec::new(),
        }
    }

    fn removes(self, a: &EaiAction) -> bool {
        match self {
            Filter::DropPlugin => a.name() == "PLUGIN",
            Filter::DropNavigation => a.name() == "NAVIGATE_TO",
        }
    }
}

/// How a run finishes scaffold replies: recorded in the session meta and the
/// batch config, set by `--scaffold-finish` / `--scaffold-filter` or a
/// template's `scaffold:` front matter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    pub finish: Finish,
    #[serde(default)]
    pub filters: Vec<Filter>,
    /// Fast Downward's time limit per instance.
    #[serde(default = "default_timeout_secs")]
    pub timeout_secs: u64,
}

fn default_timeout_secs() -> u64 {
    DEFAULT_TIMEOUT_SECS
}

/// Fast Downward's default time limit per instance in a run.
pub const DEFAULT_TIMEOUT_SECS: u64 = 60;

impl Settings {
    pub fn new(finish: Finish, filters: Vec<Filter>) -> Self {
        Settings {
            finish,
            filters,
            timeout_secs: DEFAULT_TIMEOUT_SECS,
        }
    }

    /// `FINISH` and `FILTER,...` as written on the command line (an empty filter list: none).
    pub fn parse(finish: &str, filters: &[String]) -> Result<Settings, String> {
        let finish = Finish::try_from(finish.trim().to_string())?;
        let filters = filters
            .iter()
            .map(|f| f.trim())
            .filter(|f| !f.is_empty())
            .map(|f| {
                Filter::parse(f).ok_or_else(|| {
                    format!("unknown scaffold filter `{f}` (drop_plugin, drop_navigation)")
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Settings::new(finish, filters))
    }

    /// The front matter form `FINISH, FILTER, ...`.
    pub fn parse_list(items: &[String]) -> Result<Settings, String> {
        match items.split_first() {
            Some((finish, filters)) => Settings::parse(finish, filters),
            None => Err(format!(
                "name a finishing path ({FINISH_NAMES}), then filters"
            )),
        }
    }

    pub fn timeout(&self) -> Duration {
        Duration::from_secs(self.timeout_secs.max(1))
    }

    /// `fd:astar-hmax + drop_plugin`, for lists and summaries.
    pub fn describe(&self) -> String {
        let mut s = self.finish.name();
        for f in &self.filters {
            s.push_str(" + ");
            s.push_str(f.name());
        }
        s
    }
}

/// What one filter removed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FilterRecord {
    pub filter: Filter,
    pub removed: Vec<String>,
}

/// The planner's part of a Fast Downward run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerRun {
    pub search: Search,
    pub result: Result<FdPlan, FdError>,
}

/// Everything about one scaffold run, for the session and the TUI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaffoldResult {
    pub finish: Finish,
    pub filters: Vec<Filter>,
    pub draft_domain: String,
    pub draft_problem: String,
    pub draft_notes: Vec<String>,
    /// The files used: the model's corrections where given, else the drafts.
    pub corrected_domain: String,
    pub corrected_problem: String,
    pub reply_error: Option<String>,
    pub reply_notes: Vec<String>,
    /// Parse errors and name checks of the corrected files.
    pub diagnostics: Vec<String>,
    pub model_plan: Vec<String>,
    pub planner: Option<PlannerRun>,
    /// The plan converted: the model's (LLM-PDDL) or Fast Downward's.
    pub plan: Vec<String>,
    /// The plan simulated on the corrected files (absent when they do not parse).
    pub validation: Option<Validation>,
    pub converted: Vec<ConvertedStep>,
    pub filtered: Vec<FilterRecord>,
    /// The EAI actions after the filters, as text.
    pub actions: Vec<String>,
    /// The `llm_output` for the official evaluator.
    pub output: String,
}

fn diagnostics_of(domain: &str, problem: &str, out: &mut Vec<String>) -> Option<(Domain, Problem)> {
    let d = Domain::parse(domain)
        .map_err(|e| out.push(format!("domain {e}")))
        .ok();
    let p = Problem::parse(problem)
        .map_err(|e| out.push(format!("problem {e}")))
        .ok();
    if let Some(d) = &d {
        out.extend(check_domain(d).iter().map(Diagnostic::to_string));
        if let Some(p) = &p {
            out.extend(check_problem(d, p).iter().map(Diagnostic::to_string));
        }
    }
    Some((d?, p?))
}

/// Finishes a scaffold reply: the files, the plan, its conversion and filters.
/// `planner` is needed for [`Finish::FastDownward`]; without it the result says so.
pub fn finish(
    draft: &Draft,
    reply_text: &str,
    how: Finish,
    filters: &[Filter],
    planner: Option<&FastDownward>,
    timeout: Duration,
) -> ScaffoldResult {
    let (reply, reply_error) = match reply::parse_reply(reply_text) {
        Ok(r) => (r, None),
        Err(e) => (reply::Reply::default(), Some(e.to_string())),
    };
    let domain = reply
        .corrected_domain
        .clone()
        .unwrap_or_else(|| draft.domain.clone());
    let problem = reply
        .corrected_problem
        .clone()
        .unwrap_or_else(|| draft.problem.clone());
    let mut diagnostics = Vec::new();
    let parsed = diagnostics_of(&domain, &problem, &mut diagnostics);
    let (plan, planner_run) = match how {
        Finish::LlmPddl => (reply.action_plan.clone(), None),
        Finish::FastDownward(search) => {
            let result = match planner {
                Some(fd) => fd.search(&domain, &problem, search, timeout),
                None => Err(FdError::Run(
                    crate::pddl::fast_downward::PlannerError::Missing.to_string(),
                )),
            };
            let steps = result.as_ref().map(|p| p.steps.clone()).unwrap_or_default();
            (steps, Some(PlannerRun { search, result }))
        }
    };
    let validation = parsed.as_ref().map(|(d, p)| validate(d, p, &plan));
    let converted: Vec<ConvertedStep> =
        plan.iter().map(|s| convert_step(&draft.names, s)).collect();
    let mut actions: Vec<EaiAction> = converted.iter().filter_map(|c| c.eai.clone()).collect();
    let mut filtered = Vec::new();
    for f in filters {
        let removed: Vec<String> = actions
            .iter()
            .filter(|a| f.removes(a))
            .map(|a| a.to_string())
            .collect();
        actions.retain(|a| !f.removes(a));
        filtered.push(FilterRecord {
            filter: *f,
            removed,
        });
    }
    ScaffoldResult {
        finish: how,
        filters: filters.to_vec(),
        draft_domain: draft.domain.clone(),
        draft_problem: draft.problem.clone(),
        draft_notes: draft.notes.clone(),
        corrected_domain: domain,
        corrected_problem: problem,
        reply_error,
        reply_notes: reply.notes,
        diagnostics,
        model_plan: reply.action_plan,
        planner: planner_run,
        plan,
        validation,
        converted,
        filtered,
        output: output_text(&draft.names, &actions),
        actions: actions.iter().map(|a| a.to_string()).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOMAIN: &str = "(define (domain t) (:requirements :adl)
      (:predicates (close ?o) (holds ?o) (plugged ?o) (on ?o))
      (:action walk :parameters (?o) :precondition (and) :effect (close ?o))
      (:action grab :parameters (?o) :precondition (close ?o) :effect (holds ?o))
      (:action plugin :parameters (?o) :precondition (close ?o) :effect (plugged ?o))
      (:action switchon :parameters (?o) :precondition (and (close ?o) (plugged ?o)) :effect (on ?o)))";
    const PROBLEM: &str = "(define (problem p) (:domain t) (:objects tv_410 remote_1000)
      (:init) (:goal (on tv_410)))";

    fn draft() -> Draft {
        Draft {
            domain: DOMAIN.into(),
            problem: PROBLEM.into(),
            names: EaiNames::VirtualHome(BTreeMap::from([
                ("tv_410".to_string(), ("tv".to_string(), 410)),
                (
                    "remote_1000".to_string(),
                    ("remote_control".to_string(), 1000),
                ),
            ])),
            notes: vec![],
        }
    }

    #[test]
    fn llm_pddl_validates_converts_and_filters() {
        let reply = r#"{"action_plan": ["(walk tv_410)", "(plugin tv_410)", "(switchon tv_410)"]}"#;
        let r = finish(
            &draft(),
            reply,
            Finish::LlmPddl,
            &[Filter::DropPlugin],
            None,
            Duration::from_secs(1),
        );
        assert!(r.validation.as_ref().unwrap().valid());
        assert_eq!(
            r.reply_notes,
            vec![
                "no `corrected_domain`; the draft is used",
                "no `corrected_problem`; the draft is used"
            ]
        );
        assert_eq!(r.filtered[0].removed, vec!["[PLUGIN] <tv> (410)"]);
        assert_eq!(
            r.output,
            r#"{"WALK": ["tv", 410], "SWITCHON": ["tv", 410]}"#
        );
        assert!(r.diagnostics.is_empty(), "{:?}", r.diagnostics);
    }

    #[test]
    fn corrected_files_are_checked_and_the_plan_validated_on_them() {
        let reply = serde_json::json!({
            "corrected_domain": DOMAIN.replace("(plugged ?o)) :effect (on ?o)", ") :effect (on ?o)"),
            "corrected_problem": PROBLEM.replace("(:init)", "(:init (holds cup_1))"),
            "action_plan": ["(switchon tv_410)"],
        })
        .to_string();
        let r = finish(
            &draft(),
            &reply,
            Finish::LlmPddl,
            &[],
            None,
            Duration::from_secs(1),
        );
        assert_eq!(r.diagnostics.len(), 1, "{:?}", r.diagnostics);
        assert!(
            r.diagnostics[0].contains("`cup_1` is not an object"),
            "{:?}",
            r.diagnostics
        );
        let v = r.validation.unwrap();
        assert_eq!(v.failed_at, Some(0));
        assert_eq!(
            v.steps[0].message.as_deref(),
            Some("precondition not met: (close tv_410) is false")
        );
    }

    #[test]
    fn fast_downward_without_a_planner_says_how_to_get_one() {
        let r = finish(
            &draft(),
            "{}",
            Finish::FastDownward(Search::AstarHmax),
            &[],
            None,
            Duration::from_secs(1),
        );
        let err = r.planner.unwrap().result.unwrap_err().to_string();
        assert!(err.contains("EAIW_FAST_DOWNWARD"), "{err}");
        assert_eq!(r.output, "{}");
    }

    #[test]
    fn finishing_paths_and_filters_have_names() {
        assert_eq!(
            Finish::parse("fd"),
            Some(Finish::FastDownward(Search::AstarHmax))
        );
        assert_eq!(
            Finish::parse("fd:lama-first").map(|f| f.name()),
            Some("fd:lama-first".into())
        );
        assert_eq!(Finish::parse("llm-pddl"), Some(Finish::LlmPddl));
        assert_eq!(Finish::parse("fd:lmcut"), None);
        for f in Filter::ALL {
            assert_eq!(Filter::parse(f.name()), Some(f));
        }
        // Saved sessions and configs spell them `drop-plugin`.
        assert_eq!(Filter::parse("drop-plugin"), Some(Filter::DropPlugin));
        let s: Settings =
            serde_json::from_str(r#"{"finish": "llm-pddl", "filters": ["drop-navigation"]}"#)
                .unwrap();
        assert_eq!(s.filters, [Filter::DropNavigation]);
    }
}

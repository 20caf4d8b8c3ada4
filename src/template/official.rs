//! The `official` template: the organizers' prompt of each instance. Where the
//! package ships pre-generated prompts they are used verbatim; otherwise
//! (VirtualHome goal interpretation) the organizers' template is read from the
//! package at run time and filled with our variables, the way their generator
//! does. [`organizers_template`] exposes that template for every pair whose
//! variables we compute, which is how the parity test checks the variables.

use super::dialect::{Body, Context, Dialect, Marker, Replace};
use super::error::{ErrorKind, Location, TemplateError};
use super::pysrc::string_constant;
use super::vars::{self, Vars};
use super::{Prompt, TemplateError as Error};
use crate::data::{EaiData, Env, Instance, Pair, Task};

/// The organizers' template of one pair, compiled from the package.
#[derive(Debug, Clone)]
pub struct OrganizersTemplate {
    pub pair: Pair,
    /// The package member it was read from.
    pub member: String,
    body: Body,
}

/// Where a pair's organizers' template lives and how it is filled.
struct Source {
    member: &'static str,
    /// The Python constant holding it, or `None` for a plain text file.
    constant: Option<&'static str>,
    /// `None`: `str.format`; else the markers in the organizers' replacement order.
    markers: Option<&'static [(&'static str, &'static str)]>,
}

fn source(pair: Pair) -> Option<Source> {
    use Env::*;
    use Task::*;
    Some(match (pair.env, pair.task) {
        (VirtualHome, GoalInterpretation) => Source {
            member: "virtualhome_eval/evaluation/goal_interpretation/prompts/one_shot.py",
            constant: Some("prompt"),
            markers: Some(&[
                ("<object_in_scene>", "object_in_scene"),
                ("<goal_str>", "goal_str"),
                ("<relation_types>", "relation_types"),
                ("<action_space>", "action_space"),
                ("<rel_obj_pairs>", "rel_obj_pairs"),
            ]),
        },
        (VirtualHome, SubgoalDecomposition) => Source {
            member: "virtualhome_eval/evaluation/subgoal_decomposition/prompts/meta_prompt.py",
            constant: Some("target_task_prompt"),
            markers: Some(&[
                ("<task_name>", "task_name"),
                ("<relevant_objects>", "relevant_objects"),
                ("<initial_states>", "initial_states"),
                ("<final_states>", "final_states"),
                ("<final_actions>", "final_actions"),
                ("<necessity>", "necessity"),
            ]),
        },
        (VirtualHome, ActionSequencing) => Source {
            member: "virtualhome_eval/evaluation/action_sequencing/prompts/one_shot.py",
            constant: Some("prompt"),
            markers: Some(&[
                ("<object_in_scene>", "object_in_scene"),
                ("<cur_change>", "cur_change"),
                ("<node_goals>", "node_goals"),
                ("<edge_goals>", "edge_goals"),
                ("<action_goals>", "action_goals"),
            ]),
        },
        // The organizers replace `<action_handlers` without its `>`: the `>`
        // stays after the skeletons in every official prompt. Reproduced here.
        (VirtualHome, TransitionModeling) => Source {
            member: "virtualhome_eval/evaluation/transition_modeling/prompts/one_shot.py",
            constant: Some("prompt"),
            markers: Some(&[
                ("<problem_file>", "problem_file"),
                ("<action_handlers", "action_handlers"),
            ]),
        },
        (Behavior, GoalInterpretation) => Source {
            member: "behavior_eval/evaluation/goal_interpretation/resources/prompt_template/behavior_goal_interpretation.txt",
            constant: None,
            markers: Some(&[
                ("<object_in_scene>", "object_in_scene"),
                ("<all_initial_states>", "all_initial_states"),
                ("<instructions_str>", "instructions_str"),
            ]),
        },
        (Behavior, TransitionModeling) => Source {
            member: "behavior_eval/evaluation/transition_modeling/resources/prompt_templates/prompts.py",
            // The evaluator imports `prompt2`, but the package's pre-generated
            // prompts (what the baselines were run with) are `prompt1`.
            constant: Some("prompt1"),
            markers: None,
        },
        (Behavior, SubgoalDecomposition) => Source {
            member: "behavior_eval/evaluation/subgoal_decomposition/resources/prompt_template/meta_prompt.py",
            constant: Some("target_task_info"),
            markers: Some(&[
                ("<task_name>", "task_name"),
                ("<relevant_objects>", "relevant_objects"),
                ("<initial_states>", "initial_states"),
                ("<goal_states>", "goal_states"),
            ]),
        },
        (Behavior, ActionSequencing) => Source {
            member: "behavior_eval/evaluation/action_sequencing/resources/prompt_templates/one_shot.py",
            constant: Some("prompt"),
            markers: None,
        },
    })
}

/// The organizers' template of `pair`, or `None` where we do not compute its variables.
pub fn organizers_template(
    data: &EaiData,
    pair: Pair,
) -> Result<Option<OrganizersTemplate>, Error> {
    let Some(src) = source(pair) else {
        return Ok(None);
    };
    let place = |line| Location {
        file: format!("{}!/{}", data.package().path().display(), src.member),
        line,
        column: 1,
    };
    let text = data
        .package()
        .read_text(src.member)
        .map_err(|e| Error::new(place(1), ErrorKind::Io(e.to_string())))?;
    let body_text = match src.constant {
        None => text.clone(),
        Some(name) => string_constant(&text, name)
            .map_err(|e| Error::new(place(1), ErrorKind::Io(e.to_string())))?,
    };
    let dialect = match src.markers {
        None => Dialect::Format,
        Some(list) => Dialect::Markers {
            markers: list
                .iter()
                .map(|(t, v)| Marker {
                    text: (*t).to_string(),
                    var: (*v).to_string(),
                })
                .collect(),
            replace: Replace::Chained,
        },
    };
    let known = vars::names(pair);
    let file = format!("{}!/{}", data.package().path().display(), src.member);
    let body = Body::compile(
        &body_text,
        &dialect,
        &Context {
            file: &file,
            file_text: &body_text,
            body_offset: 0,
            pair: pair.to_string(),
            known: &known,
        },
    )?;
    Ok(Some(OrganizersTemplate {
        pair,
        member: src.member.to_string(),
        body,
    }))
}

impl OrganizersTemplate {
    /// The variable values of a prompt this template produced.
    pub fn extract(&self, prompt: &str) -> Option<Vec<(String, String)>> {
        self.body.extract(prompt)
    }

    /// Like [`extract`](Self::extract), tolerating another text before the
    /// first variable (the template versions the organizers ship differ there).
    pub fn extract_after_preamble(&self, prompt: &str) -> Option<Vec<(String, String)>> {
        self.body.extract_after_preamble(prompt)
    }

    /// Its fixed text and variables in text order.
    pub fn segments(&self) -> Vec<super::dialect::Segment> {
        self.body.segments()
    }

    /// The variables it fills, in the organizers' order.
    pub fn variables(&self) -> Vec<&str> {
        self.body.variables()
    }

    /// The organizers' user prompt filled with `vars`.
    pub fn render(&self, instance: &str, vars: &Vars) -> Result<String, TemplateError> {
        self.body.render(vars).map_err(|name| {
            TemplateError::new(
                Location {
                    file: self.member.clone(),
                    line: 1,
                    column: 1,
                },
                ErrorKind::MissingVariable {
                    name,
                    instance: instance.to_string(),
                },
            )
        })
    }
}

/// The `official` prompt of `inst`: the package's own where it has one, else the
/// organizers' template filled with `vars`.
pub fn official_prompt(
    organizers: Option<&OrganizersTemplate>,
    inst: &Instance,
    vars: impl FnOnce() -> Result<Vars, crate::data::DataError>,
) -> Result<Prompt, String> {
    if let Some(p) = &inst.official_prompt {
        return Ok(Prompt {
            system: p.system.clone(),
            user: p.user.clone(),
        });
    }
    let t = organizers.ok_or_else(|| {
        format!(
            "{}: the package has no prompt for this instance and the organizers' template is not reproduced for this pair",
            inst.id
        )
    })?;
    let vars = vars().map_err(|e| e.to_string())?;
    t.render(&inst.id.to_string(), &vars)
        .map(|user| Prompt { system: None, user })
        .map_err(|e| e.to_string())
}

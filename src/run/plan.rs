//! What a run will do: the template rendered for each chosen instance into a
//! chat request (system + user messages, the provider's parameters, a
//! `response_format` when the template names a response schema), each with
//! the hash of its messages, plus the instances that failed to render, and
//! how replies are finished before scoring (scaffold, post-processing).

use super::error::RunError;
use crate::data::{EAI_EVAL_VERSION, EaiData, Instance, Pair};
use crate::digest::sha256_hex;
use crate::llm::cache::canonical_json;
use crate::llm::{ChatRequest, Message, Params, ProviderConfig};
use crate::postprocess::Step;
use crate::scaffold::Settings;
use crate::session::{ProviderInfo, TemplateInfo};
use crate::template::Prompt;
use crate::template::select::Choice;
use std::collections::HashSet;

/// One instance's request.
#[derive(Debug, Clone)]
pub struct PlannedItem {
    /// Challenge form (`scene_1_27_2`, BEHAVIOR demo names).
    pub identifier: String,
    /// The form the official outputs file carries (`27_2`, `scene_1_27_2` for
    /// VirtualHome subgoal decomposition, demo names).
    pub output_id: String,
    /// SHA-256 of the messages as canonical JSON.
    pub prompt_sha256: String,
    pub request: ChatRequest,
}

/// An instance whose prompt could not be rendered.
#[derive(Debug, Clone)]
pub struct RenderFailure {
    pub identifier: String,
    pub output_id: String,
    pub message: String,
}

/// A run ready to start.
#[derive(Debug, Clone)]
pub struct RunPlan {
    pub pair: Pair,
    pub template: TemplateInfo,
    pub provider: ProviderInfo,
    pub items: Vec<PlannedItem>,
    pub render_failures: Vec<RenderFailure>,
    /// When set, each reply is finished by the PDDL scaffold before scoring
    /// (the template's `scaffold:` default; `with_scaffold` overrides it).
    pub scaffold: Option<Settings>,
    /// The post-processing steps applied to each reply (after the scaffold,
    /// if any) before scoring: the template's `postprocess:` default;
    /// `with_postprocess` overrides it.
    pub postprocess: Vec<Step>,
    /// The prompt file the instances come from (`None`: the package's dev set).
    pub prompts: Option<String>,
}

impl RunPlan {
    /// Renders `choice` (the template named `template_name`) for the instances
    /// `ids` of `pair` — all of them when `ids` is empty — into requests for
    /// `provider`. Rendering failures become [`RenderFailure`]s, not errors.
    pub fn build(
        data: &EaiData,
        pair: Pair,
        template_name: &str,
        choice: &Choice,
        provider: &ProviderConfig,
        ids: &[String],
    ) -> Result<RunPlan, RunError> {
        let set = data.pair(pair)?;
        let instances: Vec<&Instance> = if ids.is_empty() {
            set.iter().collect()
        } else {
            ids.iter()
                .map(|id| set.find(id))
                .collect::<Result<_, _>>()?
        };
        let template = template_info(template_name, choice)?;
        let vars = super::vars::variables(data, pair)?;
        let mut seen = HashSet::new();
        let rendered = instances
            .into_iter()
            .filter(|inst| seen.insert(inst.id.to_string()))
            .map(|inst| {
                let prompt = choice.render(&vars, inst);
                (inst.id.to_string(), inst.id.package_form(pair.task), prompt)
            });
        Ok(RunPlan::assemble(
            pair, template, choice, provider, rendered, None,
        ))
    }

    /// A plan from prompts the caller rendered already (the TUI keeps
    /// per-instance variables and re-renders on a template save): the same
    /// requests and hashes as [`RunPlan::build`] gives for those prompts.
    pub fn from_prompts(
        pair: Pair,
        template_name: &str,
        choice: &Choice,
        provider: &ProviderConfig,
        prompts: Vec<(&Instance, Result<Prompt, String>)>,
    ) -> Result<RunPlan, RunError> {
        let template = template_info(template_name, choice)?;
        let mut seen = HashSet::new();
        let rendered = prompts
            .into_iter()
            .filter(|(inst, _)| seen.insert(inst.id.to_string()))
            .map(|(inst, prompt)| (inst.id.to_string(), inst.id.package_form(pair.task), prompt));
        Ok(RunPlan::assemble(
            pair, template, choice, provider, rendered, None,
        ))
    }

    /// The plan of `rendered` — (identifier, output id, the prompt or why it
    /// failed to render), in order: a request per prompt, a
    /// [`RenderFailure`] per failure, and the template's finishing steps.
    pub(super) fn assemble(
        pair: Pair,
        template: TemplateInfo,
        choice: &Choice,
        provider: &ProviderConfig,
        rendered: impl Iterator<Item = (String, String, Result<Prompt, String>)>,
        prompts: Option<String>,
    ) -> RunPlan {
        let params = request_params(choice);
        let mut items = Vec::new();
        let mut render_failures = Vec::new();
        for (identifier, output_id, prompt) in rendered {
            match prompt {
                Ok(p) => items.push(item(identifier, output_id, p, &params)),
                Err(message) => render_failures.push(RenderFailure {
                    identifier,
                    output_id,
                    message,
                }),
            }
        }
        RunPlan {
            pair,
            template,
            provider: ProviderInfo::from_config(provider),
            items,
            render_failures,
            scaffold: template_scaffold(choice),
            postprocess: template_postprocess(choice),
            prompts,
        }
    }

    /// Finishes replies with the scaffold `settings` (or not, for `None`),
    /// whatever the template says.
    pub fn with_scaffold(mut self, settings: Option<Settings>) -> Result<RunPlan, RunError> {
        if settings.is_some() && self.pair.task != crate::data::Task::ActionSequencing {
            return Err(RunError::Template {
                message: format!(
                    "--scaffold-finish: the PDDL scaffold finishes action sequencing only, not {}",
                    self.pair
                ),
            });
        }
        self.scaffold = settings;
        Ok(self)
    }

    /// Applies `steps` to the replies, whatever the template says.
    pub fn with_postprocess(mut self, steps: Vec<Step>) -> RunPlan {
        self.postprocess = steps;
        self
    }

    /// Every planned instance (rendered or not), challenge form, in order.
    pub fn instance_ids(&self) -> Vec<String> {
        self.items
            .iter()
            .map(|i| i.identifier.clone())
            .chain(self.render_failures.iter().map(|f| f.identifier.clone()))
            .collect()
    }

    /// Drops the instances in `done` (a resume: they already have a reply).
    pub fn skip(&mut self, done: &HashSet<String>) {
        self.items.retain(|i| !done.contains(&i.identifier));
        self.render_failures
            .retain(|f| !done.contains(&f.identifier));
    }

    /// Planned instances: requests plus render failures.
    pub fn len(&self) -> usize {
        self.items.len() + self.render_failures.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The template's scaffold default.
fn template_scaffold(choice: &Choice) -> Option<Settings> {
    match choice {
        Choice::Library(t) => t.meta.scaffold.clone(),
        Choice::Official(_) | Choice::Challenge => None,
    }
}

/// The template's post-processing default (what a run of it applies).
pub fn template_postprocess(choice: &Choice) -> Vec<Step> {
    match choice {
        Choice::Library(t) => t.meta.postprocess.clone(),
        Choice::Official(_) | Choice::Challenge => Vec::new(),
    }
}

/// The session's record of the template: the file's text (a variant's own
/// text) and hash, or `official`.
pub(super) fn template_info(name: &str, choice: &Choice) -> Result<TemplateInfo, RunError> {
    match choice {
        Choice::Official(_) => Ok(TemplateInfo::official(EAI_EVAL_VERSION)),
        Choice::Challenge => Err(RunError::Template {
            message: format!(
                "the `{}` template is the prompt file's own prompt; give the run a prompt file (--prompts FILE or --prompts-dir DIR)",
                crate::template::select::CHALLENGE
            ),
        }),
        Choice::Library(t) => {
            let text = match &t.variant {
                Some(v) => v.text.clone(),
                None => std::fs::read_to_string(&t.file).map_err(|e| RunError::Template {
                    message: format!("{}: cannot read the template file: {e}", t.file),
                })?,
            };
            Ok(TemplateInfo::from_text(
                name,
                Some(t.file.clone()),
                text,
                t.meta
                    .postprocess
                    .iter()
                    .map(|s| s.name().to_string())
                    .collect(),
            ))
        }
    }
}

/// One instance's request: system (if any) and user messages, `params`.
fn item(identifier: String, output_id: String, prompt: Prompt, params: &Params) -> PlannedItem {
    let (request, prompt_sha256) = request(&prompt, &output_id, params);
    PlannedItem {
        identifier,
        output_id,
        prompt_sha256,
        request,
    }
}

/// The chat request for `prompt` (keyed by `output_id` for the replay
/// provider) and the SHA-256 of its messages.
pub fn request(prompt: &Prompt, output_id: &str, params: &Params) -> (ChatRequest, String) {
    let mut messages = Vec::new();
    if let Some(s) = &prompt.system {
        messages.push(Message::system(s.clone()));
    }
    messages.push(Message::user(prompt.user.clone()));
    let hash = messages_hash(&messages);
    let request = ChatRequest::new(messages)
        .with_key(output_id.to_string())
        .with_params(params.clone());
    (request, hash)
}

/// What the template asks of the request: a JSON-schema `response_format`
/// when it names a response schema.
pub fn request_params(choice: &Choice) -> Params {
    let mut p = Params::default();
    if let Choice::Library(t) = choice
        && let Some(schema) = &t.meta.response_schema
    {
        p.response_format = Some(serde_json::json!({
            "type": "json_schema",
            "json_schema": {"name": t.meta.name, "schema": schema},
        }));
    }
    p
}

/// SHA-256 of the messages as canonical JSON.
pub fn messages_hash(messages: &[Message]) -> String {
    let v = serde_json::to_value(messages).expect("messages serialize");
    sha256_hex(canonical_json(&v).as_bytes())
}

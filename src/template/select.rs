//! Choosing a template by name for a pair — `official` or a template of the
//! library — and rendering the choice for an instance. The CLI's `prompts` and
//! the TUI both go through here.

use super::official::{OrganizersTemplate, official_prompt, organizers_template};
use super::{Library, Prompt, Template, Variables, Vars};
use crate::data::{EaiData, Instance, Pair};

/// The name of the organizers' prompt, present for every pair.
pub const OFFICIAL: &str = "official";

/// The name of the prompt file's own prompt (the challenge baseline), verbatim;
/// it renders only instances that come from a prompt file.
pub const CHALLENGE: &str = "challenge";

/// A template chosen for a pair.
#[derive(Debug, Clone)]
pub enum Choice {
    /// The package's prompt, or the organizers' template filled with our
    /// variables where the package ships no prompt.
    Official(Option<OrganizersTemplate>),
    /// The instance's prompt in the prompt file it came from.
    Challenge,
    Library(Box<Template>),
}

impl Choice {
    /// Finds `name` for `pair`: `official`, or a compiled template of `lib`.
    /// A name whose file does not compile reports that file's error.
    pub fn resolve(
        data: &EaiData,
        lib: &Library,
        pair: Pair,
        name: &str,
    ) -> Result<Choice, String> {
        if name == OFFICIAL {
            return organizers_template(data, pair)
                .map(Choice::Official)
                .map_err(|e| e.to_string());
        }
        if name == CHALLENGE {
            return Ok(Choice::Challenge);
        }
        if let Some(t) = lib.find(pair, name) {
            return Ok(Choice::Library(Box::new(t.clone())));
        }
        if let Some(v) = lib.variant(pair, name) {
            return Ok(Choice::Library(Box::new(v)));
        }
        if let Some(e) = lib.errors.iter().find(|e| {
            std::path::Path::new(&e.at.file)
                .file_stem()
                .is_some_and(|s| s == name)
        }) {
            return Err(e.to_string());
        }
        Err(format!(
            "no template `{name}` for {pair}; have: {}",
            names(lib, pair).join(", ")
        ))
    }

    pub fn is_official(&self) -> bool {
        matches!(self, Choice::Official(_))
    }

    /// The prompt for `inst`.
    pub fn render(&self, vars: &Variables, inst: &Instance) -> Result<Prompt, String> {
        match self {
            Choice::Challenge => Err(challenge_needs_a_file(inst)),
            Choice::Official(organizers) => {
                official_prompt(organizers.as_ref(), inst, || vars.compute(inst))
            }
            Choice::Library(t) => {
                let v = vars.compute(inst).map_err(|e| e.to_string())?;
                t.render(&inst.id.to_string(), &v)
                    .map_err(|e| e.to_string())
            }
        }
    }

    /// The prompt for `inst` from its variables computed earlier (the TUI
    /// keeps them per instance, so re-rendering after a template edit skips
    /// the scene loads).
    pub fn render_with(&self, vars: &Vars, inst: &Instance) -> Result<Prompt, String> {
        match self {
            Choice::Official(organizers) => {
                official_prompt(organizers.as_ref(), inst, || Ok(vars.clone()))
            }
            Choice::Challenge => Err(challenge_needs_a_file(inst)),
            Choice::Library(t) => t
                .render(&inst.id.to_string(), vars)
                .map_err(|e| e.to_string()),
        }
    }
}

/// Why `challenge` cannot render `inst`: it is not from a prompt file.
fn challenge_needs_a_file(inst: &Instance) -> String {
    format!(
        "{}: the `{CHALLENGE}` template is the prompt file's own prompt; give the run a prompt file (--prompts FILE or --prompts-dir DIR)",
        inst.id
    )
}

/// The template names available for `pair`: `official` first, then the library's.
pub fn names(lib: &Library, pair: Pair) -> Vec<String> {
    std::iter::once(OFFICIAL.to_string())
        .chain(lib.for_pair(pair).map(|t| t.meta.name.clone()))
        .collect()
}

//! `--scaffold-finish` / `--scaffold-filter` of `run` and `batch`: finish each
//! action-sequencing reply with the PDDL scaffold before it is scored.

use super::Failure;
use crate::data::Env;
use crate::scaffold::{Filter, Settings};
use clap::Args;

#[derive(Debug, Clone, Default, Args)]
pub struct ScaffoldArgs {
    /// Finish replies with the PDDL scaffold: llm-pddl, fd (= fd:astar-hmax), fd:astar-blind, fd:lama-first
    #[arg(long, value_name = "PATH")]
    pub scaffold_finish: Option<String>,
    /// The scaffold's post-filters (comma-separated: drop_plugin, drop_navigation; `none`);
    /// default: drop_navigation for BEHAVIOR, none for VirtualHome
    #[arg(
        long,
        value_name = "NAME,...",
        value_delimiter = ',',
        requires = "scaffold_finish"
    )]
    pub scaffold_filter: Vec<String>,
}

impl ScaffoldArgs {
    /// The settings the flags ask for; `None` without `--scaffold-finish`
    /// (the template's `scaffold:` default, if any, then applies).
    pub fn settings(&self, env: Env) -> Result<Option<Settings>, Failure> {
        let Some(finish) = &self.scaffold_finish else {
            return Ok(None);
        };
        let bad = |e: String| Failure::input(format!("--scaffold-finish/--scaffold-filter: {e}"));
        if self.scaffold_filter.is_empty() {
            let mut s = Settings::parse(finish, &[]).map_err(bad)?;
            s.filters = Filter::defaults(env);
            return Ok(Some(s));
        }
        let filters: Vec<String> = self
            .scaffold_filter
            .iter()
            .filter(|f| f.trim() != "none")
            .cloned()
            .collect();
        Settings::parse(finish, &filters).map(Some).map_err(bad)
    }
}

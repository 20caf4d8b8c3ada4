//! What a pair's whole-file scorer is: the [`PairScorer`] trait each of the
//! eight pairs implements (in `task::pairs`), and the [`Context`] they score
//! in (the EAI data, the planner, the initial-state rules of the symbolic
//! BEHAVIOR scenes, the caches a session reuses across runs).

use super::error::ScoreError;
use super::outputs::OutputEntry;
use super::record::Report;
use crate::data::{EaiData, Env, Pair};
use crate::pddl::fast_downward::FastDownward;
use crate::sim::behavior::InitRules;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};

/// Scoring one pair's outputs files, and the decisions the front ends make
/// per pair (whether the planner runs, what to prefetch, what to say about
/// the scores).
pub trait PairScorer: Sync {
    /// The pair this scorer scores.
    fn pair(&self) -> Pair;

    /// Scores the entries of an outputs file (a panic goes up: `Scorer::score`
    /// guards it).
    fn score(&self, cx: &Context<'_>, entries: &[OutputEntry]) -> Result<Report, ScoreError>;

    /// Whether the official metrics include Fast Downward's verdicts
    /// (transition modeling's planner success rate).
    fn uses_planner(&self) -> bool {
        false
    }

    /// The VirtualHome script files scoring `entries` loads from the derived
    /// scene cache (filled first, with a progress bar, by the CLI).
    fn scene_files(
        &self,
        _data: &EaiData,
        _entries: &[OutputEntry],
    ) -> Result<Vec<String>, ScoreError> {
        Ok(Vec::new())
    }

    /// Whether the scores come from eaiw's symbolic BEHAVIOR simulator
    /// instead of an official iGibson run.
    fn symbolic_behavior(&self) -> bool {
        false
    }
}

/// A VirtualHome name → id map, shared between runs.
pub type NameMap = Arc<Vec<(String, i64)>>;

/// What the pair scorers score with: the data, the planner, the BEHAVIOR
/// initial-state rules and the VirtualHome name maps loaded so far.
pub struct Context<'a> {
    pub data: &'a EaiData,
    pub planner: Option<FastDownward>,
    pub bh_rules: InitRules,
    names: Mutex<HashMap<String, NameMap>>,
}

impl<'a> Context<'a> {
    pub fn new(data: &'a EaiData, planner: Option<FastDownward>) -> Self {
        Context {
            data,
            planner,
            bh_rules: InitRules::default(),
            names: Mutex::new(HashMap::new()),
        }
    }

    /// The official goal-interpretation name → id map of a VirtualHome scene
    /// file (from the derived cache, computed once).
    pub fn name_map(&self, file_id: &str) -> Result<NameMap, ScoreError> {
        if let Some(m) = self
            .names
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get(file_id)
        {
            return Ok(m.clone());
        }
        let map = Arc::new(self.data.derived().get_or(
            super::vh_names::CACHE_KIND,
            file_id,
            || {
                let scene = self.data.vh_scene_json(file_id)?;
                super::vh_names::name_to_id(&scene)
                    .map_err(|e| ScoreError::Scene(file_id.to_string(), e.to_string()))
            },
        )?);
        self.names
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(file_id.to_string(), map.clone());
        Ok(map)
    }

    /// Fills the name-map cache for `ids` on every core (a 1 MB scene each).
    pub fn prefetch_names(&self, ids: &[String]) -> Result<(), ScoreError> {
        let todo: Vec<&String> = {
            let cache = self.names.lock().unwrap_or_else(PoisonError::into_inner);
            ids.iter().filter(|i| !cache.contains_key(*i)).collect()
        };
        crate::par::map(&todo, |id| self.name_map(id))
            .into_iter()
            .find_map(Result::err)
            .map_or(Ok(()), Err)
    }
}

/// `scene_1_27_2` for `27_2` or `scene_1_27_2`; other scenes unchanged.
pub fn canonical_vh(id: &str) -> String {
    crate::data::InstanceId::parse(Env::VirtualHome, id).to_string()
}

//! One line of `records.jsonl`: a finished instance — the prompt's hash, the
//! raw reply with usage, cost, latency and whether it was cached, the official
//! parse and score (`task::record::InstanceRecord`), errors, timestamps, and
//! for a scaffold run the `scaffold::ScaffoldResult` of the reply, and for a
//! run with post-processing what each step changed and the text scored.

use crate::llm::Reply;
use crate::postprocess::PostProcessed;
use crate::scaffold::ScaffoldResult;
use crate::task::record::InstanceRecord;
use serde::{Deserialize, Serialize};

/// A finished instance of a session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionRecord {
    /// Challenge form (`scene_1_27_2`, BEHAVIOR demo names).
    pub identifier: String,
    /// The identifier as the official outputs file carries it (package form).
    pub output_id: String,
    /// SHA-256 of the request's messages (canonical JSON), `None` for imports.
    pub prompt_sha256: Option<String>,
    /// The reply; `None` when the request or the rendering failed.
    pub reply: Option<Reply>,
    /// Why there is no reply (render or provider error; never a key).
    pub error: Option<String>,
    /// The official parse and score of the reply.
    pub score: Option<InstanceRecord>,
    /// Why the reply could not be scored (e.g. no planner for transition modeling).
    pub score_error: Option<String>,
    /// When the request was handed to the provider, and when it finished (ms since epoch).
    pub started_ms: Option<u64>,
    pub finished_ms: u64,
    /// A scaffold run's finishing of the reply (files, plan, Fast Downward,
    /// conversion, filters); its `output` is what was scored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scaffold: Option<Box<ScaffoldResult>>,
    /// The post-processing of the reply (or of the scaffold's output): each
    /// step with what it changed, and `output`, the `llm_output` that was
    /// scored. `reply` keeps the raw text. Absent when no step ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub postprocess: Option<PostProcessed>,
}

/// The `score_error` of a reply to an instance the package has no ground
/// truth for (a prompt file's instance outside the dev set).
pub const NO_GROUND_TRUTH: &str = "no ground truth";

impl SessionRecord {
    /// The record of an instance that got no reply: `error` says why.
    pub fn failed(identifier: String, output_id: String, error: String, finished_ms: u64) -> Self {
        SessionRecord {
            identifier,
            output_id,
            prompt_sha256: None,
            reply: None,
            error: Some(error),
            score: None,
            score_error: None,
            started_ms: None,
            finished_ms,
            scaffold: None,
            postprocess: None,
        }
    }

    /// A reply that could not be scored because the instance has no ground truth.
    pub fn no_ground_truth(&self) -> bool {
        self.score_error.as_deref() == Some(NO_GROUND_TRUTH)
    }

    /// True when there is a reply: the instance is done and a resume skips it.
    pub fn has_reply(&self) -> bool {
        self.reply.is_some()
    }

    /// The official notion of success for this reply (false without a score).
    pub fn success(&self) -> bool {
        self.score.as_ref().is_some_and(|s| s.success)
    }

    /// The reply text, if any.
    pub fn reply_text(&self) -> Option<&str> {
        self.reply.as_ref().map(|r| r.text.as_str())
    }

    /// The `llm_output` that was scored: the post-processed text when steps
    /// ran, else the scaffold's converted EAI output for a scaffold run, else
    /// the reply text.
    pub fn scored_output(&self) -> Option<&str> {
        self.reply.as_ref()?;
        match (&self.postprocess, &self.scaffold) {
            (Some(p), _) => Some(p.output.as_str()),
            (None, Some(s)) => Some(s.output.as_str()),
            (None, None) => self.reply_text(),
        }
    }
}

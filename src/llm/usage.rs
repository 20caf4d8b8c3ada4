//! Usage and cost of a run: what the finished requests spent. Cached replies
//! are counted but cost nothing and add no tokens (they were paid for before).
//! Sessions store these totals, so they deserialize too.

use super::error::LlmError;
use super::reply::Reply;
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// Totals over the finished requests of a run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunUsage {
    /// Requests that got a reply (live or cached).
    pub succeeded: u64,
    /// Of those, answered from the cache.
    pub cached: u64,
    pub failed: u64,
    /// Tokens of live replies.
    pub prompt_tokens: u64,
    pub completion_tokens: u64,
    pub reasoning_tokens: u64,
    /// USD spent by live replies with a known price.
    pub cost_usd: f64,
    /// Live replies whose cost is unknown (no price for the model, or no usage).
    pub unpriced: u64,
    /// HTTP attempts made, retries included.
    pub attempts: u64,
    /// Sum and maximum of the latencies of live replies.
    pub latency_total: Duration,
    pub latency_max: Duration,
}

impl RunUsage {
    /// Adds one finished request.
    pub fn add(&mut self, result: &Result<Reply, LlmError>) {
        match result {
            Ok(r) => {
                self.succeeded += 1;
                self.attempts += u64::from(r.attempts);
                if r.cached {
                    self.cached += 1;
                    return;
                }
                self.prompt_tokens += r.usage.prompt_tokens.unwrap_or(0);
                self.completion_tokens += r.usage.completion_tokens.unwrap_or(0);
                self.reasoning_tokens += r.usage.reasoning_tokens.unwrap_or(0);
                match r.cost_usd {
                    Some(c) => self.cost_usd += c,
                    None => self.unpriced += 1,
                }
                self.latency_total += r.latency;
                self.latency_max = self.latency_max.max(r.latency);
            }
            Err(e) => {
                self.failed += 1;
                self.attempts += u64::from(e.attempts());
            }
        }
    }

    /// Mean latency of live replies.
    pub fn latency_mean(&self) -> Option<Duration> {
        let live = self.succeeded - self.cached;
        (live > 0).then(|| self.latency_total / live as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::llm::reply::Usage;

    #[test]
    fn cached_replies_cost_nothing() {
        let live = Reply {
            text: String::new(),
            reasoning: None,
            usage: Usage {
                prompt_tokens: Some(10),
                completion_tokens: Some(20),
                reasoning_tokens: Some(5),
                total_tokens: None,
            },
            cost_usd: Some(0.25),
            latency: Duration::from_millis(100),
            cached: false,
            raw_body: String::new(),
            finish_reason: None,
            model: None,
            attempts: 2,
        };
        let cached = Reply {
            cached: true,
            attempts: 0,
            ..live.clone()
        };
        let mut u = RunUsage::default();
        u.add(&Ok(live));
        u.add(&Ok(cached));
        u.add(&Err(LlmError::Cancelled));
        assert_eq!((u.succeeded, u.cached, u.failed, u.attempts), (2, 1, 1, 2));
        assert_eq!(
            (u.prompt_tokens, u.completion_tokens, u.reasoning_tokens),
            (10, 20, 5)
        );
        assert_eq!(u.cost_usd, 0.25);
        assert_eq!(u.latency_mean(), Some(Duration::from_millis(100)));
    }
}

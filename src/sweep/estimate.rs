//! What a sweep will cost, before anything is sent: per request, whether
//! the response cache already answers it (those cost nothing), the prompt
//! tokens from the prompt's length, and the reply tokens — the cached
//! replies' mean where any of the grid is cached, else the spec's
//! `output_tokens` — priced at the provider's price.
//!
//! Prompt tokens are an estimate by a stated rule, never a tokenizer:
//! `chars/N` (default `chars/4`, the usual rule of thumb for English text
//! with BPE tokenizers; JSON-heavy prompts run closer to 3) or `words`
//! (whitespace-separated words, which is exactly what the loopback test
//! server counts). Per-message overhead of real chat formats (a few tokens
//! a message) is not added. Where cached replies of the grid carry the
//! provider's own prompt-token counts, the estimate of the rest is scaled
//! by their ratio to the rule's count for the same prompts (the provider's
//! tokenizer, measured on this grid's prompts). The sweep prints the rule
//! and the scale beside the number.

use crate::llm::{Cache, ChatRequest, Price, Provider};
use serde::{Deserialize, Serialize};

/// How prompt tokens are estimated from text.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum TokenRule {
    /// One token per this many characters, rounded up per message.
    CharsPerToken(f64),
    /// One token per whitespace-separated word.
    Words,
}

impl Default for TokenRule {
    fn default() -> Self {
        TokenRule::CharsPerToken(4.0)
    }
}

impl TryFrom<String> for TokenRule {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        if s == "words" {
            return Ok(TokenRule::Words);
        }
        s.strip_prefix("chars/")
            .and_then(|n| n.parse::<f64>().ok())
            .filter(|n| *n > 0.0)
            .map(TokenRule::CharsPerToken)
            .ok_or_else(|| format!("tokenizer `{s}`: use `chars/N` (e.g. `chars/4`) or `words`"))
    }
}

impl From<TokenRule> for String {
    fn from(r: TokenRule) -> String {
        match r {
            TokenRule::CharsPerToken(n) => format!("chars/{n}"),
            TokenRule::Words => "words".into(),
        }
    }
}

impl TokenRule {
    /// The estimated tokens of one message's text.
    pub fn tokens(self, text: &str) -> u64 {
        match self {
            TokenRule::CharsPerToken(n) => (text.chars().count() as f64 / n).ceil() as u64,
            TokenRule::Words => text.split_whitespace().count() as u64,
        }
    }

    /// The estimated prompt tokens of a request (every message's content).
    pub fn prompt_tokens(self, request: &ChatRequest) -> u64 {
        request
            .messages
            .iter()
            .map(|m| self.tokens(&m.content))
            .sum()
    }
}

/// One request of the grid, looked up in the cache.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    pub prompt_tokens: u64,
    /// The cached reply's completion tokens, when the cache answers it.
    pub cached: Option<u64>,
    /// The prompt tokens the provider reported for the cached reply.
    pub cached_prompt: Option<u64>,
}

/// Looks `request` up without sending it.
pub fn item(
    rule: TokenRule,
    provider: &dyn Provider,
    cache: Option<&Cache>,
    request: &ChatRequest,
) -> Item {
    let reply = cache.and_then(|c| {
        let material = provider.cache_material(request)?;
        c.get(&Cache::key(&material)).ok().flatten()
    });
    Item {
        prompt_tokens: rule.prompt_tokens(request),
        cached: reply
            .as_ref()
            .map(|r| r.usage.completion_tokens.unwrap_or(0)),
        cached_prompt: reply.and_then(|r| r.usage.prompt_tokens),
    }
}

/// The estimate of a set of requests.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    pub requests: usize,
    pub cached: usize,
    /// Prompt and reply tokens of the requests to send (cached ones excluded).
    pub prompt_tokens: u64,
    pub completion_tokens: u64,
    /// Reply tokens per request: from the cached replies, else assumed.
    pub completion_per_request: u64,
    pub completion_from_cache: bool,
    /// USD at the provider's price (`None`: no price known).
    pub cost_usd: Option<f64>,
    pub tokenizer: String,
    /// The factor the rule's prompt tokens were scaled by (reported /
    /// estimated over the cached replies that report prompt tokens), and
    /// how many replies it came from; `None`: no such reply, unscaled.
    pub scale: Option<(f64, usize)>,
}

impl Estimate {
    /// Sums `items`; `output_tokens` per reply where no cached reply tells.
    pub fn of(
        items: &[Item],
        rule: TokenRule,
        output_tokens: u64,
        price: Option<Price>,
    ) -> Estimate {
        let cached: Vec<u64> = items.iter().filter_map(|i| i.cached).collect();
        let (per, from_cache) = if cached.is_empty() {
            (output_tokens, false)
        } else {
            (cached.iter().sum::<u64>() / cached.len() as u64, true)
        };
        let to_send: Vec<&Item> = items.iter().filter(|i| i.cached.is_none()).collect();
        let measured: Vec<(u64, u64)> = items
            .iter()
            .filter_map(|i| i.cached_prompt.map(|r| (i.prompt_tokens, r)))
            .filter(|(e, _)| *e > 0)
            .collect();
        let scale = (!measured.is_empty()).then(|| {
            let (e, r) = measured
                .iter()
                .fold((0u64, 0u64), |(a, b), (e, r)| (a + e, b + r));
            (r as f64 / e as f64, measured.len())
        });
        let raw: u64 = to_send.iter().map(|i| i.prompt_tokens).sum();
        let prompt_tokens = match scale {
            Some((f, _)) => (raw as f64 * f).round() as u64,
            None => raw,
        };
        let completion_tokens = per * to_send.len() as u64;
        Estimate {
            requests: items.len(),
            cached: cached.len(),
            prompt_tokens,
            completion_tokens,
            completion_per_request: per,
            completion_from_cache: from_cache,
            cost_usd: price.map(|p| p.cost(prompt_tokens, completion_tokens)),
            tokenizer: String::from(rule),
            scale,
        }
    }

    /// The lines printed before asking.
    pub fn lines(&self) -> Vec<String> {
        let share = if self.requests == 0 {
            0.0
        } else {
            100.0 * self.cached as f64 / self.requests as f64
        };
        vec![
            format!(
                "requests: {} at most (arms stopped early send fewer); cached: {} ({share:.1} %)",
                self.requests, self.cached
            ),
            format!(
                "estimated tokens to send: {} in (rule {}{}) + {} out ({} per reply, {})",
                self.prompt_tokens,
                self.tokenizer,
                self.scale.map_or(String::new(), |(f, n)| format!(
                    ", ×{f:.3} as the provider counted {n} cached prompt(s)"
                )),
                self.completion_tokens,
                self.completion_per_request,
                if self.completion_from_cache {
                    "the cached replies' mean"
                } else {
                    "assumed: output_tokens"
                }
            ),
            match self.cost_usd {
                Some(c) => format!("estimated cost: ${c:.4} at most"),
                None => "estimated cost: unknown (no price for the model: price_input / price_output in its provider table)".into(),
            },
        ]
    }
}

/// The estimate against what the provider reported, over the requests sent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Calibration {
    pub requests: usize,
    pub estimated_prompt_tokens: u64,
    pub reported_prompt_tokens: u64,
}

impl Calibration {
    /// From `(estimated, reported)` prompt tokens of each request sent.
    pub fn of(pairs: impl IntoIterator<Item = (u64, u64)>) -> Calibration {
        let mut c = Calibration {
            requests: 0,
            estimated_prompt_tokens: 0,
            reported_prompt_tokens: 0,
        };
        for (e, r) in pairs {
            c.requests += 1;
            c.estimated_prompt_tokens += e;
            c.reported_prompt_tokens += r;
        }
        c
    }

    /// `(estimated − reported) / reported`, `None` when nothing was reported.
    pub fn relative_error(&self) -> Option<f64> {
        (self.reported_prompt_tokens > 0).then(|| {
            (self.estimated_prompt_tokens as f64 - self.reported_prompt_tokens as f64)
                / self.reported_prompt_tokens as f64
        })
    }

    pub fn line(&self) -> String {
        format!(
            "estimate check: the {} request(s) sent were estimated at {} prompt tokens; the provider reported {}{}",
            self.requests,
            self.estimated_prompt_tokens,
            self.reported_prompt_tokens,
            self.relative_error()
                .map_or(String::new(), |e| format!(" ({:+.1} %)", 100.0 * e))
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::llm::Message;

    #[test]
    fn rules_count_as_stated_and_cached_requests_cost_nothing() {
        let r = ChatRequest::new(vec![
            Message::system("be brief"),
            Message::user("pick up  the cup"),
        ]);
        assert_eq!(TokenRule::Words.prompt_tokens(&r), 6);
        assert_eq!(TokenRule::CharsPerToken(4.0).prompt_tokens(&r), 2 + 4);
        assert_eq!(
            TokenRule::try_from("chars/3.5".to_string()),
            Ok(TokenRule::CharsPerToken(3.5))
        );
        assert!(TokenRule::try_from("bpe".to_string()).is_err());
        let items = [
            Item {
                prompt_tokens: 100,
                cached: None,
                cached_prompt: None,
            },
            Item {
                prompt_tokens: 300,
                cached: Some(50),
                cached_prompt: None,
            },
            Item {
                prompt_tokens: 200,
                cached: None,
                cached_prompt: None,
            },
        ];
        let price = Price {
            input_per_mtok: 1.0,
            output_per_mtok: 10.0,
        };
        let e = Estimate::of(&items, TokenRule::Words, 400, Some(price));
        assert_eq!(
            (e.requests, e.cached, e.prompt_tokens, e.completion_tokens),
            (3, 1, 300, 100)
        );
        assert!(e.completion_from_cache);
        assert!((e.cost_usd.unwrap() - (300.0 + 1000.0) / 1e6).abs() < 1e-12);
        let e = Estimate::of(&items[..1], TokenRule::Words, 400, None);
        assert_eq!((e.completion_tokens, e.cost_usd), (400, None));
        assert!(e.lines()[2].contains("unknown"));
        assert_eq!(e.scale, None);
        // A cached reply whose provider counted 360 tokens where the rule said 300:
        // the prompts still to send are scaled by 1.2.
        let mut measured = items.to_vec();
        measured[1].cached_prompt = Some(360);
        let e = Estimate::of(&measured, TokenRule::Words, 400, None);
        assert_eq!((e.prompt_tokens, e.scale), (360, Some((1.2, 1))));
        assert!(e.lines()[1].contains("×1.200"), "{}", e.lines()[1]);
    }
}

//! What a sweep runs: the spec (a small TOML file, or the same fields from
//! flags), its arms — every variant × every setting, each a session of
//! its own — and the order in which the instances are asked for.
//!
//! ```toml
//! name = "gi-blocks"             # names the state file and the arms' sessions
//! env = "virtualhome"
//! task = "goal_interpretation"
//! template = "relevance_family"  # every variant of this family …
//! variants = []                  # … or these templates / variants
//! baseline = "relevance_family@default"   # default: the first arm
//! ids = []                       # default: every dev instance …
//! limit = 40                     # … or the first N of the shuffled order
//! seed = 0                       # the order: SHA-256 of "seed:identifier"
//! batch = 10                     # instances per look
//! alpha = 0.05
//! rule = "pocock"                # bonferroni | pocock | obrien-fleming
//! stop_better = false
//! tokenizer = "chars/4"          # or "words": how prompt tokens are estimated
//! output_tokens = 400            # per reply, where no cached reply tells
//! [[setting]]                    # none: one setting "default"
//! name = "low"
//! reasoning_effort = "low"       # also temperature, top_p, max_tokens, seed,
//!                                # thinking_budget, thinking_level
//! ```

use super::estimate::TokenRule;
use super::sequential::Rule;
use crate::data::{Env, Pair, Task};
use crate::digest::sha256_hex;
use crate::llm::Params;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One provider setting of the grid: parameters laid over the provider's.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Setting {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_p: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reasoning_effort: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_tokens: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thinking_budget: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thinking_level: Option<String>,
}

impl Setting {
    /// The parameters this setting sets (the rest stay the provider's).
    pub fn params(&self) -> Params {
        Params {
            temperature: self.temperature,
            top_p: self.top_p,
            reasoning_effort: self.reasoning_effort.clone(),
            max_tokens: self.max_tokens,
            seed: self.seed,
            thinking_budget: self.thinking_budget,
            thinking_level: self.thinking_level.clone(),
            ..Params::default()
        }
    }

    /// `name:key=value,key=value` (the `--setting` flag; `name:` optional).
    pub fn parse_flag(text: &str, index: usize) -> Result<Setting, String> {
        let (name, pairs) = match text.split_once(':') {
            Some((n, rest)) if !n.contains('=') => (n.trim().to_string(), rest),
            _ => (format!("s{}", index + 1), text),
        };
        let mut table = toml::Table::new();
        table.insert("name".into(), toml::Value::String(name));
        for kv in pairs.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (k, v) = kv
                .split_once('=')
                .ok_or_else(|| format!("--setting `{text}`: write key=value, not `{kv}`"))?;
            let (k, v) = (k.trim(), v.trim());
            let value = v
                .parse::<i64>()
                .map(toml::Value::Integer)
                .or_else(|_| v.parse::<f64>().map(toml::Value::Float))
                .unwrap_or_else(|_| toml::Value::String(v.to_string()));
            table.insert(k.to_string(), value);
        }
        toml::Value::Table(table)
            .try_into()
            .map_err(|e| format!("--setting `{text}`: {e}"))
    }
}

fn default_batch() -> usize {
    20
}
fn default_alpha() -> f64 {
    0.05
}
fn default_output_tokens() -> u64 {
    400
}

/// A sweep's description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    pub name: String,
    pub env: Env,
    pub task: Task,
    /// A family: every variant of it is an arm's template.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub template: Option<String>,
    /// Templates or variants, each an arm's template (after the family's, if both).
    #[serde(default)]
    pub variants: Vec<String>,
    /// The baseline arm (`variant@setting`, or a variant: its first setting); default the first arm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baseline: Option<String>,
    #[serde(default)]
    pub ids: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit: Option<usize>,
    #[serde(default)]
    pub seed: u64,
    #[serde(default = "default_batch")]
    pub batch: usize,
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    #[serde(default)]
    pub rule: Rule,
    #[serde(default)]
    pub stop_better: bool,
    #[serde(default)]
    pub tokenizer: TokenRule,
    #[serde(default = "default_output_tokens")]
    pub output_tokens: u64,
    #[serde(default, rename = "setting")]
    pub settings: Vec<Setting>,
}

/// One arm: a template (variant) under one setting, written to its own session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Arm {
    /// `variant@setting`.
    pub name: String,
    pub variant: String,
    pub setting: Setting,
    pub session: String,
}

impl Spec {
    /// Reads a spec file; errors name the file (TOML errors their line).
    pub fn read(path: &Path) -> Result<Spec, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let spec: Spec = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        spec.check()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(spec)
    }

    /// The values that make no sweep.
    pub fn check(&self) -> Result<(), String> {
        crate::session::store::check_name(&self.name).map_err(|e| format!("name: {e}"))?;
        if self.batch == 0 {
            return Err("batch: at least 1 instance per look".into());
        }
        if !(self.alpha > 0.0 && self.alpha < 0.5) {
            return Err(format!("alpha = {}: give a level in (0, 0.5)", self.alpha));
        }
        if self.template.is_none() && self.variants.is_empty() {
            return Err("name a family (`template = \"NAME\"`) or `variants = [...]`".into());
        }
        let mut seen = Vec::new();
        for s in &self.settings {
            if s.name.is_empty() || s.name.contains(['@', '/']) || seen.contains(&&s.name) {
                return Err(format!(
                    "setting `{}`: each setting needs its own name without `@` or `/`",
                    s.name
                ));
            }
            seen.push(&s.name);
        }
        Ok(())
    }

    pub fn pair(&self) -> Pair {
        Pair::new(self.env, self.task)
    }

    /// SHA-256 of the spec as JSON: a resumed sweep must be the same sweep.
    pub fn sha256(&self) -> String {
        sha256_hex(serde_json::to_string(self).unwrap_or_default().as_bytes())
    }

    /// The settings, or one `default` setting (the provider's parameters).
    pub fn settings(&self) -> Vec<Setting> {
        if self.settings.is_empty() {
            vec![Setting {
                name: "default".into(),
                ..Setting::default()
            }]
        } else {
            self.settings.clone()
        }
    }

    /// Every arm: `variants` (resolved by the caller: the family's variants,
    /// then the listed ones) × the settings, the baseline first.
    pub fn arms(&self, variants: &[String]) -> Result<Vec<Arm>, String> {
        let mut arms = Vec::new();
        for v in variants {
            for s in self.settings() {
                let part = crate::session::store::name_part;
                let session = format!("{}.{}.{}", part(&self.name), part(v), part(&s.name));
                if arms.iter().any(|a: &Arm| a.session == session) {
                    return Err(format!(
                        "arms `{v}@{}` and another one would share session `{session}`; rename a setting or variant",
                        s.name
                    ));
                }
                arms.push(Arm {
                    name: format!("{v}@{}", s.name),
                    variant: v.clone(),
                    setting: s,
                    session,
                });
            }
        }
        if arms.is_empty() {
            return Err("the grid has no arm".into());
        }
        if let Some(b) = &self.baseline {
            let at = arms
                .iter()
                .position(|a| a.name == *b || a.variant == *b)
                .ok_or_else(|| {
                    let names: Vec<&str> = arms.iter().map(|a| a.name.as_str()).collect();
                    format!(
                        "baseline `{b}` is not an arm; the arms: {}",
                        names.join(", ")
                    )
                })?;
            let base = arms.remove(at);
            arms.insert(0, base);
        }
        Ok(arms)
    }

    /// `ids` (or every identifier of `all`) in the sweep's order, cut to `limit`.
    pub fn order(&self, all: &[String]) -> Vec<String> {
        let mut ids: Vec<String> = if self.ids.is_empty() {
            all.to_vec()
        } else {
            self.ids.clone()
        };
        let mut seen = std::collections::HashSet::new();
        ids.retain(|i| seen.insert(i.clone()));
        ids.sort_by_cached_key(|id| sha256_hex(format!("{}:{id}", self.seed).as_bytes()));
        if let Some(n) = self.limit {
            ids.truncate(n);
        }
        ids
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<Spec, String> {
        let s: Spec = toml::from_str(text).map_err(|e| e.to_string())?;
        s.check()?;
        Ok(s)
    }

    const HEAD: &str =
        "name = \"s\"\nenv = \"virtualhome\"\ntask = \"goal_interpretation\"\ntemplate = \"fam\"\n";

    #[test]
    fn arms_are_variants_times_settings_with_the_baseline_first() {
        let s = spec(&format!(
            "{HEAD}baseline = \"fam+x@hot\"\n[[setting]]\nname = \"cold\"\ntemperature = 0.0\n[[setting]]\nname = \"hot\"\ntemperature = 1.0\nreasoning_effort = \"low\"\n"
        ))
        .unwrap();
        let arms = s.arms(&["fam".into(), "fam+x".into()]).unwrap();
        let names: Vec<&str> = arms.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, ["fam+x@hot", "fam@cold", "fam@hot", "fam+x@cold"]);
        assert_eq!(arms[0].session, "s.fam-x.hot");
        assert_eq!(
            arms[0].setting.params().reasoning_effort.as_deref(),
            Some("low")
        );
        let e = spec(&format!(
            "{HEAD}[[setting]]\nname = \"a\"\ntemprature = 1\n"
        ))
        .unwrap_err();
        assert!(e.contains("temprature"), "{e}");
        let e = spec(&format!("{HEAD}baseline = \"zz\"\n"))
            .unwrap()
            .arms(&["fam".into()])
            .unwrap_err();
        assert!(e.contains("not an arm"), "{e}");
    }

    #[test]
    fn the_order_is_a_seeded_shuffle_cut_to_the_limit() {
        let all: Vec<String> = (0..50).map(|i| format!("id{i}")).collect();
        let s = spec(&format!("{HEAD}limit = 10\n")).unwrap();
        let a = s.order(&all);
        assert_eq!(a.len(), 10);
        assert_eq!(a, s.order(&all));
        assert_ne!(a, all[..10].to_vec());
        let other = Spec { seed: 1, ..s };
        assert_ne!(other.order(&all), a);
    }

    #[test]
    fn setting_flags_read_like_the_file() {
        let s = Setting::parse_flag("hot:temperature=1,reasoning_effort=low", 0).unwrap();
        assert_eq!(s.name, "hot");
        assert_eq!(s.temperature, Some(1.0));
        let s = Setting::parse_flag("temperature=0.5", 1).unwrap();
        assert_eq!(s.name, "s2");
        assert!(Setting::parse_flag("x:nope=1", 0).is_err());
    }
}

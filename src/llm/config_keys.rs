//! Key checks shared by the provider config (`eaiw.toml`) and the batch
//! config: secrets refused wherever they are written, unknown keys refused
//! with the nearest known key ("did you mean").
//!
//! A secret is recognised by its key, at any depth (a word `apikey`,
//! `secret`, `password`, `authorization`, `bearer`, `credential(s)` in its
//! name, or `key`, `token`, `auth`, `cookie` as its last word: `api_key`,
//! `X-Api-Key`, `accessToken`, not `stop_token_ids`) or by its value (`Bearer …`, `Basic …`, or a string that
//! starts like a provider key: `sk-`, `sk_`, `gsk_`, `xai-`, `hf_`, `AIza`).
//! `headers` is refused as such: eaiw sends no custom HTTP headers, so such
//! a table would travel in the request body and be saved with the session.

use serde_json::Value;

/// Words of a key's name that mark a secret wherever they are.
const SECRET_WORDS: &[&str] = &[
    "apikey",
    "secret",
    "password",
    "passwd",
    "authorization",
    "bearer",
    "credential",
    "credentials",
];

/// Words that mark a secret as the last word of a key (`api_key`,
/// `access_token`), not inside one (`stop_token_ids`).
const SECRET_LAST_WORDS: &[&str] = &["key", "token", "auth", "cookie"];

/// How provider keys usually start (OpenAI, Anthropic, Groq, xAI, Hugging Face, Google).
const SECRET_PREFIXES: &[&str] = &["sk-", "sk_", "gsk_", "xai-", "hf_", "AIza"];

/// Why `key` (holding `value`) looks like a secret, or `None`. `path` is the
/// key's dotted place, for the message; nested tables and arrays are searched.
pub fn secret_in(path: &str, key: &str, value: &Value) -> Option<String> {
    if key.eq_ignore_ascii_case("headers") {
        return Some(format!(
            "`{path}`: eaiw sends no custom HTTP headers; a `headers` table would go into the request body and be saved with the session. The API key comes only from the environment variable named in `api_key_env`"
        ));
    }
    let words = key_words(key);
    if words.iter().any(|w| SECRET_WORDS.contains(&w.as_str()))
        || words
            .last()
            .is_some_and(|w| SECRET_LAST_WORDS.contains(&w.as_str()))
    {
        return Some(format!(
            "`{path}`: an API key or other secret must not be written in a file: export it in an environment variable and name that variable in `api_key_env`"
        ));
    }
    match value {
        Value::String(s) if looks_like_secret(s) => Some(format!(
            "`{path}`: the value looks like an API key or credential; a secret must not be written in a file: export it in an environment variable and name that variable in `api_key_env`"
        )),
        Value::Object(map) => map
            .iter()
            .find_map(|(k, v)| secret_in(&format!("{path}.{k}"), k, v)),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, v)| secret_in(&format!("{path}[{i}]"), "", v)),
        _ => None,
    }
}

fn looks_like_secret(s: &str) -> bool {
    let t = s.trim_start();
    let lower = t.to_ascii_lowercase();
    lower.starts_with("bearer ")
        || lower.starts_with("basic ")
        || SECRET_PREFIXES
            .iter()
            .any(|p| t.starts_with(p) && t.len() >= p.len() + 8)
}

/// The lower-case words of a key name: split at non-alphanumerics and at
/// lower → upper case changes (`X-Api-Key` → x, api, key; `apiKey` → api, key).
fn key_words(key: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut cur = String::new();
    let mut prev_lower = false;
    for c in key.chars() {
        if !c.is_ascii_alphanumeric() {
            if !cur.is_empty() {
                words.push(std::mem::take(&mut cur));
            }
            prev_lower = false;
            continue;
        }
        if c.is_ascii_uppercase() && prev_lower && !cur.is_empty() {
            words.push(std::mem::take(&mut cur));
        }
        prev_lower = c.is_ascii_lowercase() || c.is_ascii_digit();
        cur.push(c.to_ascii_lowercase());
    }
    if !cur.is_empty() {
        words.push(cur);
    }
    words
}

/// The known key nearest to `key` when it is near enough to be a typo of it.
pub fn did_you_mean<'a>(key: &str, known: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let key = key.to_ascii_lowercase();
    known
        .into_iter()
        .map(|k| {
            (
                k,
                strsim::damerau_levenshtein(&key, &k.to_ascii_lowercase()),
            )
        })
        .filter(|(k, d)| *d <= typo_distance(k.len().min(key.len())))
        .min_by_key(|(_, d)| *d)
        .map(|(k, _)| k)
}

/// Edits allowed for a typo: none under 3 characters, 1 up to 5, else 2.
fn typo_distance(len: usize) -> usize {
    match len {
        0..=2 => 0,
        3..=5 => 1,
        _ => 2,
    }
}

/// "unknown key `k`" with a "did you mean" when one is near.
pub fn unknown_key_message<'a>(key: &str, known: impl IntoIterator<Item = &'a str>) -> String {
    let known: Vec<&str> = known.into_iter().collect();
    match did_you_mean(key, known.iter().copied()) {
        Some(k) => format!("unknown key; did you mean `{k}`?"),
        None => format!("unknown key; the keys here are {}", known.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn secrets_are_found_by_key_name_at_any_depth_and_by_value() {
        let s = |k: &str, v: Value| secret_in(k, k, &v);
        assert!(s("api_key", json!("x")).is_some());
        assert!(s("apiKey", json!("x")).is_some());
        assert!(
            s("headers", json!({"X-Org": "acme"}))
                .unwrap()
                .contains("no custom HTTP headers")
        );
        assert!(
            s("extra_body", json!({"auth": {"token": "t"}}))
                .unwrap()
                .contains("extra_body.auth")
        );
        assert!(s("user", json!("Bearer abc")).is_some());
        assert!(s("user", json!("sk-proj-0123456789")).is_some());
        assert!(
            s("stop", json!(["x", "sk-ant-0123456789abc"]))
                .unwrap()
                .contains("stop[1]")
        );
        // Ordinary pass-through keys and values are not secrets.
        assert!(s("max_output_tokens", json!(10)).is_none());
        assert!(s("top_k", json!(5)).is_none());
        assert!(s("verbosity", json!("low")).is_none());
        assert!(s("user", json!("sk")).is_none());
        assert!(s("stop", json!(["keyboard"])).is_none());
    }

    fn s_none(key: &str) -> bool {
        secret_in(key, key, &json!([1])).is_none()
    }

    #[test]
    fn near_keys_are_suggested_far_ones_are_not() {
        let known = ["cache", "out", "provider", "pair"];
        assert_eq!(did_you_mean("cach", known), Some("cache"));
        assert_eq!(did_you_mean("pairs", known), Some("pair"));
        assert_eq!(did_you_mean("Provder", known), Some("provider"));
        assert_eq!(did_you_mean("verbosity", known), None);
        assert_eq!(did_you_mean("ou", known), None);
        assert_eq!(
            unknown_key_message("cach", known),
            "unknown key; did you mean `cache`?"
        );
        assert!(unknown_key_message("zzz", known).contains("cache, out"));
        assert!(s_none("stop_token_ids"));
    }
}

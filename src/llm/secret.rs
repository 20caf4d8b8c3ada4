//! The API key: read from a named environment variable, never printed.
//!
//! [`ApiKey`] has no `Display` and a `Debug` that shows only that a key is
//! there; [`ApiKey::redact`] scrubs it from any text that came back from a
//! server (some echo the key in their 401 message).

use std::fmt;

/// A secret API key.
#[derive(Clone, PartialEq, Eq)]
pub struct ApiKey(String);

impl ApiKey {
    /// Reads the key from `var`; `None` when unset or empty.
    pub fn from_env(var: &str) -> Option<ApiKey> {
        std::env::var(var)
            .ok()
            .map(|k| k.trim().to_string())
            .filter(|k| !k.is_empty())
            .map(ApiKey)
    }

    /// The key, for the `Authorization` header only.
    pub(crate) fn expose(&self) -> &str {
        &self.0
    }

    /// `text` with every occurrence of the key (and of any 8+ character
    /// fragment of it that a server may echo) replaced by `[redacted]`.
    pub fn redact(&self, text: &str) -> String {
        let mut out = text.replace(&self.0, "[redacted]");
        let k = &self.0;
        if k.len() >= 16 && k.is_char_boundary(8) && k.is_char_boundary(k.len() - 8) {
            // Servers that mask a key show its head or tail; scrub both.
            for piece in [&k[..8], &k[k.len() - 8..]] {
                out = out.replace(piece, "[redacted]");
            }
        }
        out
    }
}

impl fmt::Debug for ApiKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("ApiKey(<redacted>)")
    }
}

#[cfg(test)]
mod tests {
    use super::ApiKey;

    #[test]
    fn debug_and_redact_hide_the_key() {
        let k = ApiKey("sk-abcdefgh12345678zz".into());
        assert_eq!(format!("{k:?}"), "ApiKey(<redacted>)");
        let r = k.redact("bad key sk-abcdefgh12345678zz and sk-abcde*** ...345678zz");
        assert!(!r.contains("sk-abcdefgh12345678zz"));
        assert!(!r.contains("345678zz"), "{r}");
    }
}

//! The replay provider: answers from an outputs file in the official
//! submission shape, `[{"identifier": ..., "llm_output": ...}]`, by the
//! request's `key`, so an existing result file can be browsed and rescored
//! like a live run. Replies are not cached (they cost nothing already).

use super::error::LlmError;
use super::provider::{BoxFuture, Observer, Provider};
use super::reply::Reply;
use super::request::ChatRequest;
use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Maps an identifier to the form used for lookup (e.g. an alias resolver).
pub type KeyNormalizer = Box<dyn Fn(&str) -> String + Send + Sync>;

/// Replies read from one outputs file.
pub struct Replay {
    name: String,
    file: PathBuf,
    /// Normalised identifier → (llm_output as text, the entry as JSON).
    outputs: HashMap<String, (String, String)>,
    normalize: Option<KeyNormalizer>,
}

impl Replay {
    /// Loads `file`, looking identifiers up exactly as written.
    pub fn load(file: impl AsRef<Path>) -> Result<Replay, LlmError> {
        Replay::load_with(file, None)
    }

    /// Loads `file`; both the file's identifiers and request keys pass through
    /// `normalize` (the caller's alias rule, e.g. `scene_1_429_1` = `429_1`).
    pub fn load_with(
        file: impl AsRef<Path>,
        normalize: Option<KeyNormalizer>,
    ) -> Result<Replay, LlmError> {
        let file = file.as_ref().to_path_buf();
        let err = |message: String| LlmError::ReplayFile {
            file: file.clone(),
            message,
        };
        let text =
            std::fs::read_to_string(&file).map_err(|e| err(format!("cannot read it: {e}")))?;
        let entries: Vec<Value> = serde_json::from_str(&text).map_err(|e| {
            err(format!(
                "not a JSON list of {{\"identifier\", \"llm_output\"}} objects: {e}"
            ))
        })?;
        let mut replay = Replay {
            name: format!("replay:{}", file.display()),
            file: file.clone(),
            outputs: HashMap::new(),
            normalize,
        };
        for (i, entry) in entries.iter().enumerate() {
            let id = entry
                .get("identifier")
                .and_then(|v| {
                    v.as_str()
                        .map(str::to_string)
                        .or_else(|| v.as_i64().map(|n| n.to_string()))
                })
                .ok_or_else(|| err(format!("entry {i} has no string `identifier`")))?;
            let output = match entry.get("llm_output") {
                Some(Value::String(s)) => s.clone(),
                Some(Value::Null) | None => {
                    return Err(err(format!("entry {i} (`{id}`) has no `llm_output`")));
                }
                Some(other) => other.to_string(),
            };
            let key = replay.lookup_key(&id);
            if replay
                .outputs
                .insert(key, (output, entry.to_string()))
                .is_some()
            {
                return Err(err(format!(
                    "identifier `{id}` appears twice (again at entry {i})"
                )));
            }
        }
        Ok(replay)
    }

    fn lookup_key(&self, id: &str) -> String {
        match &self.normalize {
            Some(f) => f(id),
            None => id.to_string(),
        }
    }

    /// How many outputs the file holds.
    pub fn len(&self) -> usize {
        self.outputs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }

    /// Whether the file has an output for identifier `id`.
    pub fn contains(&self, id: &str) -> bool {
        self.outputs.contains_key(&self.lookup_key(id))
    }

    fn answer(&self, request: &ChatRequest) -> Result<Reply, LlmError> {
        let key = request
            .key
            .as_deref()
            .ok_or_else(|| LlmError::ReplayNoKey {
                file: self.file.clone(),
            })?;
        let (text, entry) =
            self.outputs
                .get(&self.lookup_key(key))
                .ok_or_else(|| LlmError::ReplayMissing {
                    file: self.file.clone(),
                    key: key.to_string(),
                })?;
        Ok(Reply::offline(text.clone(), entry.clone()))
    }
}

impl Provider for Replay {
    fn name(&self) -> &str {
        &self.name
    }

    fn concurrency(&self) -> usize {
        64
    }

    fn cache_material(&self, _request: &ChatRequest) -> Option<Value> {
        None
    }

    fn complete_observed<'a>(
        &'a self,
        request: &'a ChatRequest,
        _observe: Observer<'a>,
    ) -> BoxFuture<'a, Result<Reply, LlmError>> {
        let answer = self.answer(request);
        Box::pin(async move { answer })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, text: &str) -> PathBuf {
        let f = dir.join("outputs.json");
        std::fs::write(&f, text).unwrap();
        f
    }

    #[tokio::test]
    async fn answers_by_identifier_with_aliases() {
        let dir = tempfile::tempdir().unwrap();
        let f = write(
            dir.path(),
            r#"[{"identifier":"scene_1_27_2","llm_output":"{\"a\": 1}"},{"identifier":"b","llm_output":[1,2]}]"#,
        );
        let norm: KeyNormalizer =
            Box::new(|s: &str| s.strip_prefix("scene_1_").unwrap_or(s).to_string());
        let r = Replay::load_with(&f, Some(norm)).unwrap();
        assert_eq!(r.len(), 2);
        let reply = r
            .complete(&ChatRequest::user("x").with_key("27_2"))
            .await
            .unwrap();
        assert_eq!(reply.text, "{\"a\": 1}");
        assert!(!reply.cached);
        assert_eq!(
            r.complete(&ChatRequest::user("x").with_key("b"))
                .await
                .unwrap()
                .text,
            "[1,2]"
        );
        let e = r
            .complete(&ChatRequest::user("x").with_key("zz"))
            .await
            .unwrap_err();
        assert!(
            e.to_string().contains("no llm_output for identifier `zz`"),
            "{e}"
        );
        assert!(matches!(
            r.complete(&ChatRequest::user("x")).await,
            Err(LlmError::ReplayNoKey { .. })
        ));
        assert!(r.cache_material(&ChatRequest::user("x")).is_none());
    }

    #[test]
    fn bad_files_name_the_entry() {
        let dir = tempfile::tempdir().unwrap();
        let e = Replay::load(write(dir.path(), r#"[{"identifier":"a"}]"#))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("entry 0 (`a`) has no `llm_output`"), "{e}");
        let e = Replay::load(write(
            dir.path(),
            r#"[{"identifier":"a","llm_output":"1"},{"identifier":"a","llm_output":"2"}]"#,
        ))
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("appears twice"), "{e}");
        assert!(Replay::load(write(dir.path(), "{")).is_err());
    }
}

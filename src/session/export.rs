//! The batch config (`eaiw export` writes it, `eaiw batch --config` runs it):
//! the provider with every parameter (never the key), the cache mode, the
//! output directory, and one `[[pair]]` per pair — several make a full
//! submission — each pinning its template by SHA-256 beside a copy of the
//! file, its post-processing and its instance set.
//!
//! ```toml
//! out = "runs/gpt5-t5"
//! cache = "read_write"
//! [provider]            # ProviderInfo: base_url, model, api_key_env, params, limits, retries, prices
//! [[pair]]
//! env = "virtualhome"
//! task = "goal_interpretation"
//! template = "t5"
//! template_file = "run.templates/virtualhome/goal_interpretation/t5.md"  # relative to this file
//! template_sha256 = "…"
//! postprocess = ["strip_reasoning", "extract_json"]  # absent: the template's default
//! ids = []              # empty: every instance
//! prompts = "eval/virtualhome_goal_interpretation_prompts.json"  # absent: the dev set
//! ```

use super::error::SessionError;
use super::meta::{ProviderInfo, SessionMeta};
use crate::data::{Env, Pair, Task};
use crate::digest::sha256_hex;
use crate::llm::config_keys;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One pair of a batch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairJob {
    pub env: Env,
    pub task: Task,
    /// The template's name (`official` for the organizers' prompts).
    pub template: String,
    /// The pinned copy of the template file, relative to the config file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub template_file: Option<String>,
    /// SHA-256 of that file's text; a batch refuses a file that differs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub template_sha256: Option<String>,
    /// The post-processing steps applied before scoring, in order (`[]`:
    /// none); absent: the template's `postprocess:` default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub postprocess: Option<Vec<crate::postprocess::Step>>,
    /// Challenge-form identifiers; empty means every instance of the pair.
    #[serde(default)]
    pub ids: Vec<String>,
    /// The session to write (and resume); default derived from the config.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub session: Option<String>,
    /// The prompt file the instances come from (relative to the current
    /// directory, as `out`); absent: the package's dev set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prompts: Option<String>,
    /// The PDDL scaffold's finishing path and filters (`[pair.scaffold]`
    /// `finish = "fd:astar-hmax"`, `filters = ["drop_plugin"]`, `timeout_secs`);
    /// absent: the template's default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scaffold: Option<crate::scaffold::Settings>,
}

impl PairJob {
    pub fn pair(&self) -> Pair {
        Pair::new(self.env, self.task)
    }
}

/// A batch config file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatchConfig {
    /// The output directory (relative to the current directory).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub out: Option<String>,
    /// `read_write` (default), `refresh` or `off`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cache: Option<String>,
    pub provider: ProviderInfo,
    #[serde(rename = "pair")]
    pub pairs: Vec<PairJob>,
}

impl BatchConfig {
    /// Reads a config file; errors name the file (and line for TOML errors).
    pub fn read(path: &Path) -> Result<BatchConfig, SessionError> {
        let text = std::fs::read_to_string(path).map_err(SessionError::io(path))?;
        let syntax = |e: toml::de::Error| SessionError::Config {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let table: toml::Table = toml::from_str(&text).map_err(syntax)?;
        check_keys(&table).map_err(|message| SessionError::Config {
            path: path.to_path_buf(),
            message,
        })?;
        let config: BatchConfig = toml::from_str(&text).map_err(syntax)?;
        if config.pairs.is_empty() {
            return Err(SessionError::Config {
                path: path.to_path_buf(),
                message: "no [[pair]] table: nothing to run".into(),
            });
        }
        Ok(config)
    }

    /// The template text of `job`, read from its pinned file and checked
    /// against its hash; `None` for `official` and `challenge`. The path is returned too.
    pub fn template_text(
        &self,
        config_path: &Path,
        job: &PairJob,
    ) -> Result<Option<(PathBuf, String)>, SessionError> {
        let Some(file) = &job.template_file else {
            use crate::template::select::{CHALLENGE, OFFICIAL};
            if job.template == OFFICIAL || job.template == CHALLENGE {
                return Ok(None);
            }
            return Err(SessionError::Config {
                path: config_path.to_path_buf(),
                message: format!(
                    "pair {}: template `{}` has no template_file; export pins one",
                    job.pair(),
                    job.template
                ),
            });
        };
        let base = config_path.parent().unwrap_or(Path::new("."));
        let path = base.join(file);
        let text = std::fs::read_to_string(&path).map_err(SessionError::io(&path))?;
        if let Some(want) = &job.template_sha256 {
            let got = sha256_hex(text.as_bytes());
            if &got != want {
                return Err(SessionError::Config {
                    path: path.clone(),
                    message: format!(
                        "the template's SHA-256 is {got}, the config pins {want}: the file changed since export; export again or restore it"
                    ),
                });
            }
        }
        Ok(Some((path, text)))
    }
}

/// Refuses what `BatchConfig`'s reader would silently drop: an unknown key
/// (with the nearest known one) and a secret anywhere in `[provider]`.
fn check_keys(table: &toml::Table) -> Result<(), String> {
    let json = |v: &toml::Value| crate::llm::config::toml_to_json(v);
    check_table(table, "", &["out", "cache", "provider", "pair"])?;
    if let Some(toml::Value::Table(p)) = table.get("provider") {
        let known = field_names(&ProviderInfo::from_config(
            &crate::llm::ProviderConfig::ad_hoc("u", "m", None),
        ));
        for (k, v) in p {
            if let Some(why) = config_keys::secret_in(&format!("provider.{k}"), k, &json(v))
                && !known.contains(k)
            {
                return Err(why);
            }
        }
        check_table(
            p,
            "provider.",
            &known.iter().map(String::as_str).collect::<Vec<_>>(),
        )?;
        if let Some(toml::Value::Table(params)) = p.get("params") {
            let known = field_names(&crate::llm::Params::default());
            check_table(
                params,
                "provider.params.",
                &known.iter().map(String::as_str).collect::<Vec<_>>(),
            )?;
            if let Some(extra) = params.get("extra")
                && let Some(why) =
                    config_keys::secret_in("provider.params.extra", "extra", &json(extra))
            {
                return Err(why);
            }
        }
    }
    if let Some(toml::Value::Array(pairs)) = table.get("pair") {
        let known = [
            "env",
            "task",
            "template",
            "template_file",
            "template_sha256",
            "postprocess",
            "ids",
            "session",
            "scaffold",
            "prompts",
        ];
        for (i, job) in pairs.iter().enumerate() {
            if let toml::Value::Table(job) = job {
                check_table(job, &format!("pair[{i}]."), &known)?;
                if let Some(toml::Value::Table(s)) = job.get("scaffold") {
                    let scaffold = ["finish", "filters", "timeout_secs"];
                    check_table(s, &format!("pair[{i}].scaffold."), &scaffold)?;
                }
            }
        }
    }
    Ok(())
}

/// An error for the first key of `table` outside `known`.
fn check_table(table: &toml::Table, place: &str, known: &[&str]) -> Result<(), String> {
    match table.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => Err(format!(
            "`{place}{k}`: {}",
            config_keys::unknown_key_message(k, known.iter().copied())
        )),
        None => Ok(()),
    }
}

/// The field names `value` serializes with (every field: none is skipped).
fn field_names(value: &impl Serialize) -> Vec<String> {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// Writes the batch config of session `meta` to `out` and, for a template
/// file, its pinned copy under `<out stem>.templates/<env>/<task>/`.
/// Returns the files written.
pub fn export(
    meta: &SessionMeta,
    out: &Path,
    batch_out: &str,
) -> Result<Vec<PathBuf>, SessionError> {
    export_from(meta, out, batch_out, &format!("session `{}`", meta.name))
}

/// [`export`], the header naming `origin` as what the config was exported
/// from (a session, or a template planned without one).
pub fn export_from(
    meta: &SessionMeta,
    out: &Path,
    batch_out: &str,
    origin: &str,
) -> Result<Vec<PathBuf>, SessionError> {
    let provider = meta.provider.clone().ok_or_else(|| SessionError::Config {
        path: out.to_path_buf(),
        message: format!(
            "session `{}` is an import (no provider): there is nothing to re-run; export a session made by `eaiw run` or `eaiw batch`",
            meta.name
        ),
    })?;
    if let Some(why) = config_keys::secret_in(
        "provider.params.extra",
        "extra",
        &serde_json::Value::Object(provider.params.extra.clone()),
    ) {
        return Err(SessionError::Config {
            path: out.to_path_buf(),
            message: format!(
                "session `{}` was run with a secret in its provider's parameters ({why}); it is not copied into a config",
                meta.name
            ),
        });
    }
    let mut written = Vec::new();
    let mut job = PairJob {
        env: meta.env,
        task: meta.task,
        template: meta.template.name.clone(),
        template_file: None,
        template_sha256: None,
        postprocess: Some(meta.postprocess.clone()),
        ids: if meta.instances.is_empty() {
            Vec::new()
        } else {
            meta.instances.clone()
        },
        session: None,
        scaffold: meta.scaffold.clone(),
        prompts: meta.prompts.clone(),
    };
    if let Some(text) = &meta.template.text {
        let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("batch");
        let rel = format!(
            "{stem}.templates/{}/{}/{}.md",
            meta.env.name(),
            meta.task.name(),
            meta.template.name
        );
        let path = out.parent().unwrap_or(Path::new(".")).join(&rel);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(SessionError::io(dir))?;
        }
        crate::atomic::write(&path, text.as_bytes()).map_err(SessionError::io(&path))?;
        written.extend(copy_response_schema(meta, text, &path)?);
        written.push(path);
        job.template_file = Some(rel);
        job.template_sha256 = Some(meta.template.sha256.clone());
    }
    let config = BatchConfig {
        out: Some(batch_out.to_string()),
        cache: meta.cache_mode.clone(),
        provider,
        pairs: vec![job],
    };
    let text = toml::to_string(&config).map_err(|e| SessionError::Config {
        path: out.to_path_buf(),
        message: format!("cannot write TOML: {e}"),
    })?;
    let text = format!(
        "# Batch config exported from {origin} by eaiw {}; run with `eaiw batch --config {}`.\n# Add [[pair]] tables for more pairs. The API key is read from the environment only.\n{text}",
        super::meta::TOOL_VERSION,
        out.display()
    );
    crate::atomic::write(out, text.as_bytes()).map_err(SessionError::io(out))?;
    written.push(out.to_path_buf());
    Ok(written)
}

/// A template's `response_schema` names a file relative to the template: it
/// is copied from beside the session's template file to beside the pinned
/// copy, so `batch --config` finds it. `None` when there is none.
fn copy_response_schema(
    meta: &SessionMeta,
    text: &str,
    pinned: &Path,
) -> Result<Option<PathBuf>, SessionError> {
    let Some(file) = &meta.template.file else {
        return Ok(None);
    };
    let front = crate::template::front::parse(file, text).map_err(|e| SessionError::Config {
        path: PathBuf::from(file),
        message: e.to_string(),
    })?;
    let Some((schema, _)) = front.get("response_schema") else {
        return Ok(None);
    };
    let from = Path::new(file)
        .parent()
        .unwrap_or(Path::new("."))
        .join(schema);
    let to = pinned.parent().unwrap_or(Path::new(".")).join(schema);
    let bytes = std::fs::read(&from).map_err(SessionError::io(&from))?;
    if let Some(dir) = to.parent() {
        std::fs::create_dir_all(dir).map_err(SessionError::io(dir))?;
    }
    crate::atomic::write(&to, &bytes).map_err(SessionError::io(&to))?;
    Ok(Some(to))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::llm::ProviderConfig;
    use crate::postprocess::Step;
    use crate::session::meta::{Source, TemplateInfo};

    #[test]
    fn a_batch_api_provider_is_exported_as_one_and_runs_as_one_again() {
        use crate::llm::Price;
        use crate::llm::batch_api::{Mode, Requeue};
        let dir = tempfile::tempdir().unwrap();
        let pair = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
        let mut meta = SessionMeta::new("s", pair, Source::Run, TemplateInfo::imported());
        let mut c = ProviderConfig::ad_hoc("http://127.0.0.1:9/v1", "m", None);
        c.mode = Mode::Batch;
        c.batch.poll = std::time::Duration::from_millis(500);
        c.batch.max_requests = 10;
        c.batch.requeue = Requeue::Sync;
        c.batch_price_given = Some(Price {
            input_per_mtok: 0.5,
            output_per_mtok: 2.0,
        });
        meta.provider = Some(ProviderInfo::from_config(&c));
        let out = dir.path().join("run.toml");
        export(&meta, &out, "runs/x").unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains("mode = \"batch\""), "{text}");
        let again = BatchConfig::read(&out).unwrap().provider.to_config();
        assert_eq!(again.mode, Mode::Batch);
        assert_eq!(again.batch, c.batch);
        assert_eq!(again.batch_price_given, c.batch_price_given);
        // A session written before batch mode was recorded reads as sync.
        let mut old = serde_json::to_value(meta.provider.as_ref().unwrap()).unwrap();
        for k in [
            "mode",
            "batch_poll_secs",
            "batch_requeue",
            "batch_price_input",
        ] {
            old.as_object_mut().unwrap().remove(k);
        }
        let old: ProviderInfo = serde_json::from_value(old).unwrap();
        assert_eq!(old.to_config().mode, Mode::Sync);
        assert_eq!(
            old.to_config().batch.poll,
            crate::llm::batch_api::BatchSettings::default().poll
        );
        // A hand-written config with a mode that does not exist is refused.
        std::fs::write(&out, text.replace("mode = \"batch\"", "mode = \"bulk\"")).unwrap();
        let e = BatchConfig::read(&out).unwrap_err().to_string();
        assert!(e.contains("bulk") || e.contains("mode"), "{e}");
    }

    #[test]
    fn export_round_trips_and_pins_the_template_text() {
        let dir = tempfile::tempdir().unwrap();
        let pair = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
        let text = "---\ndescription: d\n---\nhello {{x}}\n".to_string();
        let mut meta = SessionMeta::new(
            "s",
            pair,
            Source::Run,
            TemplateInfo::from_text("t5", None, text.clone(), vec!["strip".into()]),
        );
        let mut c = ProviderConfig::ad_hoc("http://127.0.0.1:9/v1", "m", Some("MY_KEY".into()));
        c.params.reasoning_effort = Some("medium".into());
        c.params.extra.insert("top_k".into(), serde_json::json!(5));
        meta.provider = Some(ProviderInfo::from_config(&c));
        meta.instances = vec!["scene_1_27_2".into()];
        meta.postprocess = vec![Step::StripReasoning, Step::DropPlugin];
        let out = dir.path().join("run.toml");
        let written = export(&meta, &out, "runs/x").unwrap();
        assert_eq!(written.len(), 2);
        let config = BatchConfig::read(&out).unwrap();
        assert_eq!(config.provider, meta.provider.clone().unwrap());
        assert_eq!(config.pairs[0].ids, ["scene_1_27_2"]);
        assert_eq!(
            config.pairs[0].postprocess,
            Some(vec![Step::StripReasoning, Step::DropPlugin])
        );
        // The scaffold filters' spelling in a saved config is read as the step.
        let old = std::fs::read_to_string(&out)
            .unwrap()
            .replace("\"drop_plugin\"", "\"drop-plugin\"");
        std::fs::write(&out, old).unwrap();
        let config = BatchConfig::read(&out).unwrap();
        assert_eq!(
            config.pairs[0].postprocess,
            Some(vec![Step::StripReasoning, Step::DropPlugin])
        );
        let (path, got) = config
            .template_text(&out, &config.pairs[0])
            .unwrap()
            .unwrap();
        assert_eq!(got, text);
        assert!(path.ends_with("run.templates/virtualhome/goal_interpretation/t5.md"));
        // The key's variable is named; no key value can be there (none was ever given).
        assert!(std::fs::read_to_string(&out).unwrap().contains("MY_KEY"));
        std::fs::write(&path, "changed").unwrap();
        let e = config
            .template_text(&out, &config.pairs[0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("file changed since export"), "{e}");
    }

    #[test]
    fn export_copies_the_response_schema_beside_the_pinned_template() {
        let dir = tempfile::tempdir().unwrap();
        let lib = dir.path().join("lib");
        std::fs::create_dir_all(&lib).unwrap();
        std::fs::write(lib.join("t5.schema.json"), "{\"type\": \"object\"}").unwrap();
        let text = "---\nresponse_schema: t5.schema.json\n---\nhello\n".to_string();
        let file = lib.join("t5.md").display().to_string();
        let pair = Pair::new(Env::Behavior, Task::GoalInterpretation);
        let mut meta = SessionMeta::new(
            "s",
            pair,
            Source::Run,
            TemplateInfo::from_text("t5", Some(file), text, Vec::new()),
        );
        meta.provider = Some(ProviderInfo::from_config(&ProviderConfig::ad_hoc(
            "http://127.0.0.1:9/v1",
            "m",
            None,
        )));
        let out = dir.path().join("run.toml");
        let written = export(&meta, &out, "runs/x").unwrap();
        let copy = dir
            .path()
            .join("run.templates/behavior/goal_interpretation/t5.schema.json");
        assert!(written.contains(&copy), "{written:?}");
        assert_eq!(
            std::fs::read_to_string(copy).unwrap(),
            "{\"type\": \"object\"}"
        );
        std::fs::remove_file(lib.join("t5.schema.json")).unwrap();
        let e = export(&meta, &out, "runs/x").unwrap_err().to_string();
        assert!(e.contains("t5.schema.json"), "{e}");
    }

    #[test]
    fn batch_config_refuses_unknown_keys_and_secrets() {
        let dir = tempfile::tempdir().unwrap();
        let mut meta = SessionMeta::new(
            "s",
            Pair::new(Env::VirtualHome, Task::GoalInterpretation),
            Source::Run,
            TemplateInfo::from_text("t", None, "x".into(), Vec::new()),
        );
        meta.provider = Some(ProviderInfo::from_config(&ProviderConfig::ad_hoc(
            "http://127.0.0.1:9/v1",
            "m",
            None,
        )));
        let out = dir.path().join("run.toml");
        export(&meta, &out, "runs/x").unwrap();
        let good = std::fs::read_to_string(&out).unwrap();
        assert!(BatchConfig::read(&out).is_ok());
        let read_with = |edit: &dyn Fn(&str) -> String| {
            std::fs::write(&out, edit(&good)).unwrap();
            BatchConfig::read(&out).unwrap_err().to_string()
        };
        let e = read_with(&|t| t.replacen("out = ", "cach = \"off\"\nout = ", 1));
        assert!(
            e.contains("`cach`: unknown key; did you mean `cache`?"),
            "{e}"
        );
        let e = read_with(&|t| {
            t.replace(
                "[provider]\n",
                "[provider]\napi_key = \"sk-live-1234567890\"\n",
            )
        });
        assert!(
            e.contains("`provider.api_key`: an API key") && !e.contains("sk-live"),
            "{e}"
        );
        let e = read_with(&|t| t.replace("[provider]\n", "[provider]\nconcurency = 3\n"));
        assert!(e.contains("did you mean `concurrency`"), "{e}");
        let e = read_with(&|t| {
            format!(
                "{t}\n[provider.params.extra.headers]\nAuthorization = \"Bearer sk-live-1234567890\"\n"
            )
        });
        assert!(
            e.contains("no custom HTTP headers") && !e.contains("sk-live"),
            "{e}"
        );
        // A session saved with a secret among its parameters is not exported.
        let mut p = meta.provider.clone().unwrap();
        p.params
            .extra
            .insert("x_api_key".into(), serde_json::json!("k"));
        meta.provider = Some(p);
        let e = export(&meta, &out, "runs/x").unwrap_err().to_string();
        assert!(e.contains("provider.params.extra.x_api_key"), "{e}");
    }
}

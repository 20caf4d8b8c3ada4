//! The HTTP calls of the batch API, relative to the provider's `base_url`:
//! `POST files` (multipart, `purpose=batch`), `GET files/{id}/content`,
//! `POST batches`, `GET batches/{id}`, `POST batches/{id}/cancel` and
//! `GET batches` (to find a job whose creation reply was lost). Transport
//! errors and retryable statuses are retried with the provider's policy,
//! except job creation (a retried create could start a second job; the
//! driver looks the job up by its input file instead).

use crate::digest::sha256_hex;
use crate::llm::config::ProviderConfig;
use crate::llm::error::LlmError;
use crate::llm::retry::{RetryPolicy, retry_after, retryable_status};
use crate::llm::secret::ApiKey;
use reqwest::header::{AUTHORIZATION, CONTENT_TYPE, HeaderValue};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::time::Duration;

/// Line counts of a job as the provider reports them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct JobCounts {
    pub total: u64,
    pub completed: u64,
    pub failed: u64,
}

/// A batch job as the provider describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct ProviderJob {
    pub id: String,
    /// `validating`, `in_progress`, `finalizing`, `completed`, `failed`,
    /// `expired`, `cancelling`, `cancelled`.
    pub status: String,
    pub input_file_id: Option<String>,
    pub output_file_id: Option<String>,
    pub error_file_id: Option<String>,
    pub counts: JobCounts,
    /// The job-level errors of a `failed` job, joined.
    pub errors: Option<String>,
    pub created_at: Option<u64>,
    pub completed_at: Option<u64>,
}

impl ProviderJob {
    /// Whether the provider has stopped working on the job.
    pub fn is_terminal(&self) -> bool {
        matches!(
            self.status.as_str(),
            "completed" | "failed" | "expired" | "cancelled"
        )
    }

    fn parse(v: &Value) -> Option<ProviderJob> {
        let s = |k: &str| v.get(k).and_then(Value::as_str).map(str::to_string);
        let n = |p: &str| v.pointer(p).and_then(Value::as_u64).unwrap_or(0);
        let errors = v
            .pointer("/errors/data")
            .and_then(Value::as_array)
            .filter(|e| !e.is_empty())
            .map(|e| {
                e.iter()
                    .map(|x| {
                        let code = x.get("code").and_then(Value::as_str).unwrap_or("error");
                        let msg = x.get("message").and_then(Value::as_str).unwrap_or("");
                        format!("{code}: {msg}")
                    })
                    .collect::<Vec<_>>()
                    .join("; ")
            });
        Some(ProviderJob {
            id: s("id")?,
            status: s("status")?,
            input_file_id: s("input_file_id"),
            output_file_id: s("output_file_id"),
            error_file_id: s("error_file_id"),
            counts: JobCounts {
                total: n("/request_counts/total"),
                completed: n("/request_counts/completed"),
                failed: n("/request_counts/failed"),
            },
            errors,
            created_at: v.get("created_at").and_then(Value::as_u64),
            completed_at: ["completed_at", "expired_at", "cancelled_at", "failed_at"]
                .iter()
                .find_map(|k| v.get(*k).and_then(Value::as_u64)),
        })
    }
}

/// The batch endpoints of one provider.
#[derive(Debug)]
pub struct BatchClient {
    name: String,
    base: String,
    key: Option<ApiKey>,
    key_env: Option<String>,
    http: reqwest::Client,
    retry: RetryPolicy,
    timeout: Duration,
}

/// A failed call, and whether trying again may help.
struct Failed {
    error: LlmError,
    retryable: bool,
    hint: Option<Duration>,
}

impl BatchClient {
    /// The client for `config` (the key read from `config.api_key_env`).
    pub fn new(config: &ProviderConfig) -> Result<BatchClient, LlmError> {
        let key = crate::llm::openai::api_key(config)?;
        let http = crate::llm::openai::http_client(config, reqwest::Client::builder())?;
        Ok(BatchClient {
            name: config.name.clone(),
            base: config.base_url.trim_end_matches('/').to_string(),
            key,
            key_env: config.api_key_env.clone(),
            http,
            retry: config.retry.clone(),
            timeout: config.timeout,
        })
    }

    /// Uploads a JSONL input file; returns its id.
    pub async fn upload(&self, jsonl: &[u8]) -> Result<String, LlmError> {
        // A hand-written multipart body: reqwest's `multipart` feature pulls
        // in mime_guess for one fixed content type. The boundary is the
        // content's own hash, so the content cannot contain it.
        let boundary = format!("eaiw-{}", &sha256_hex(jsonl)[..32]);
        let mut body = format!(
            "--{boundary}\r\nContent-Disposition: form-data; name=\"purpose\"\r\n\r\nbatch\r\n--{boundary}\r\nContent-Disposition: form-data; name=\"file\"; filename=\"eaiw-batch.jsonl\"\r\nContent-Type: application/jsonl\r\n\r\n"
        )
        .into_bytes();
        body.extend_from_slice(jsonl);
        body.extend_from_slice(format!("\r\n--{boundary}--\r\n").as_bytes());
        let content_type = format!("multipart/form-data; boundary={boundary}");
        let v = self
            .call("POST", "files", Some((content_type, body)), true)
            .await?;
        self.field(&v, "id", "files")
    }

    /// The text of a file (a job's output or error file).
    pub async fn download(&self, file_id: &str) -> Result<String, LlmError> {
        self.call_text("GET", &format!("files/{file_id}/content"), None, true)
            .await
    }

    /// Creates a job from an uploaded file (not retried: see the module doc).
    pub async fn create(
        &self,
        input_file_id: &str,
        completion_window: &str,
    ) -> Result<ProviderJob, LlmError> {
        let body = json!({
            "input_file_id": input_file_id,
            "endpoint": "/v1/chat/completions",
            "completion_window": completion_window,
            "metadata": {"created_by": "eaiw"},
        });
        let v = self
            .call(
                "POST",
                "batches",
                Some(("application/json".into(), body.to_string().into_bytes())),
                false,
            )
            .await?;
        self.job(&v, "batches")
    }

    pub async fn retrieve(&self, id: &str) -> Result<ProviderJob, LlmError> {
        let path = format!("batches/{id}");
        let v = self.call("GET", &path, None, true).await?;
        self.job(&v, &path)
    }

    pub async fn cancel(&self, id: &str) -> Result<ProviderJob, LlmError> {
        let path = format!("batches/{id}/cancel");
        let v = self.call("POST", &path, None, true).await?;
        self.job(&v, &path)
    }

    /// The most recent jobs (one page of 100), newest first.
    pub async fn list(&self) -> Result<Vec<ProviderJob>, LlmError> {
        let v = self.call("GET", "batches?limit=100", None, true).await?;
        Ok(v.get("data")
            .and_then(Value::as_array)
            .map(|d| d.iter().filter_map(ProviderJob::parse).collect())
            .unwrap_or_default())
    }

    fn job(&self, v: &Value, path: &str) -> Result<ProviderJob, LlmError> {
        ProviderJob::parse(v).ok_or_else(|| self.bad(path, v))
    }

    fn field(&self, v: &Value, key: &str, path: &str) -> Result<String, LlmError> {
        v.get(key)
            .and_then(Value::as_str)
            .map(str::to_string)
            .ok_or_else(|| self.bad(path, v))
    }

    fn bad(&self, path: &str, v: &Value) -> LlmError {
        LlmError::BadReply {
            provider: self.name.clone(),
            message: format!("the reply of `{path}` lacks the expected fields"),
            excerpt: self.redact(&v.to_string().chars().take(300).collect::<String>()),
        }
    }

    async fn call(
        &self,
        method: &str,
        path: &str,
        body: Option<(String, Vec<u8>)>,
        retry: bool,
    ) -> Result<Value, LlmError> {
        let text = self.call_text(method, path, body, retry).await?;
        serde_json::from_str(&text).map_err(|e| LlmError::BadReply {
            provider: self.name.clone(),
            message: format!("the reply of `{path}` is not JSON ({e})"),
            excerpt: self.redact(&text.chars().take(300).collect::<String>()),
        })
    }

    async fn call_text(
        &self,
        method: &str,
        path: &str,
        body: Option<(String, Vec<u8>)>,
        retry: bool,
    ) -> Result<String, LlmError> {
        let mut attempts = 0;
        loop {
            attempts += 1;
            match self.attempt(method, path, body.as_ref(), attempts).await {
                Ok(text) => return Ok(text),
                Err(f) => {
                    if !retry || !f.retryable || attempts > self.retry.max_retries {
                        return Err(f.error);
                    }
                    tokio::time::sleep(self.retry.delay(attempts, f.hint)).await;
                }
            }
        }
    }

    async fn attempt(
        &self,
        method: &str,
        path: &str,
        body: Option<&(String, Vec<u8>)>,
        attempts: u32,
    ) -> Result<String, Failed> {
        let url = format!("{}/{path}", self.base);
        let mut req = match method {
            "POST" => self.http.post(&url),
            _ => self.http.get(&url),
        }
        .timeout(self.timeout);
        if let Some((ct, bytes)) = body {
            req = req.header(CONTENT_TYPE, ct.as_str()).body(bytes.clone());
        }
        if let Some(key) = &self.key {
            let mut v =
                HeaderValue::from_str(&format!("Bearer {}", key.expose())).map_err(|_| Failed {
                    error: LlmError::Connection {
                        provider: self.name.clone(),
                        message: format!(
                            "the API key in {} has characters not allowed in an HTTP header",
                            self.key_env.as_deref().unwrap_or("?")
                        ),
                        attempts,
                    },
                    retryable: false,
                    hint: None,
                })?;
            v.set_sensitive(true);
            req = req.header(AUTHORIZATION, v);
        }
        let transport = |e: reqwest::Error| Failed {
            error: LlmError::Connection {
                provider: self.name.clone(),
                message: self.redact(&format!("{method} {path}: {e}")),
                attempts,
            },
            retryable: true,
            hint: None,
        };
        let resp = req.send().await.map_err(transport)?;
        let status = resp.status().as_u16();
        let hint = retry_after(resp.headers());
        let text = resp.text().await.map_err(transport)?;
        if (200..300).contains(&status) {
            return Ok(text);
        }
        let message = serde_json::from_str::<Value>(&text)
            .ok()
            .and_then(|v| {
                v.pointer("/error/message")
                    .and_then(Value::as_str)
                    .map(str::to_string)
            })
            .unwrap_or_else(|| text.chars().take(300).collect());
        Err(Failed {
            error: LlmError::Api {
                provider: self.name.clone(),
                status,
                message: self.redact(&format!("{method} {path}: {message}")),
                attempts,
            },
            retryable: retryable_status(status),
            hint,
        })
    }

    /// `text` without the key (server texts may echo it).
    pub(crate) fn redact(&self, text: &str) -> String {
        match &self.key {
            Some(k) => k.redact(text),
            None => text.to_string(),
        }
    }
}

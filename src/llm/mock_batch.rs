//! The batch endpoints of the loopback test server ([`super::mock_server`]),
//! as OpenAI's Batch API shapes them: `POST /v1/files` (multipart, the
//! `file` part kept), `GET /v1/files/{id}/content`, `POST /v1/batches`,
//! `GET /v1/batches` (newest first), `GET /v1/batches/{id}`,
//! `POST /v1/batches/{id}/cancel`.
//!
//! A job is `in_progress` for the server's batch delay after its creation,
//! then `completed`: each line answered as the chat endpoint would answer it
//! (the echo, or the behaviour of a matching `when_prompt_contains` rule),
//! 2xx lines in the output file, the others in the error file. Knobs: the
//! delay, the next job expiring with only its first N lines answered (the
//! rest `batch_expired` in the error file), the next job failing validation;
//! a cancelled job ends `cancelled` with every line `batch_cancelled`.
//! Counters say how many files, jobs and polls the server saw.

use super::mock_reply::{Behavior, Recorded, completion, echo, rule_for};
use serde_json::{Value, json};
use std::collections::{HashMap, VecDeque};
use std::sync::Mutex;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// What the batch endpoints saw.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BatchCounters {
    pub uploads: usize,
    pub jobs_created: usize,
    pub retrieves: usize,
    pub downloads: usize,
    pub cancels: usize,
    pub lists: usize,
    /// Lines of each created job, in creation order.
    pub lines_per_job: Vec<usize>,
}

/// How a new job will end.
#[derive(Debug, Clone, PartialEq)]
enum Ending {
    Complete,
    /// Expires with only this many lines answered.
    Expire(usize),
    /// Fails validation with this message.
    Fail(String),
}

struct Job {
    id: String,
    input_file_id: String,
    lines: Vec<Value>,
    created: Instant,
    created_at: u64,
    delay: Duration,
    ending: Ending,
    cancelled: bool,
    ended: Option<Ended>,
}

/// How a job ended.
struct Ended {
    status: String,
    output: Option<String>,
    error: Option<String>,
    done: u64,
    failed: u64,
    at: u64,
}

#[derive(Default)]
struct Inner {
    files: HashMap<String, String>,
    jobs: Vec<Job>,
    next_id: usize,
    delay: Duration,
    endings: VecDeque<Ending>,
    counters: BatchCounters,
}

/// The batch state of one server.
#[derive(Default)]
pub(crate) struct BatchState {
    inner: Mutex<Inner>,
}

fn unix_now() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

impl BatchState {
    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().expect("batch state lock")
    }

    pub(crate) fn set_delay(&self, delay: Duration) {
        self.lock().delay = delay;
    }

    pub(crate) fn expire_next(&self, answered: usize) {
        self.lock().endings.push_back(Ending::Expire(answered));
    }

    pub(crate) fn fail_next(&self, message: &str) {
        self.lock()
            .endings
            .push_back(Ending::Fail(message.to_string()));
    }

    pub(crate) fn counters(&self) -> BatchCounters {
        self.lock().counters.clone()
    }

    /// The status and body for a batch-API request, or `None` when the
    /// path is not one of them.
    pub(crate) fn respond(
        &self,
        req: &Recorded,
        rules: &Mutex<Vec<(String, Behavior)>>,
    ) -> Option<(u16, String)> {
        let path = req
            .path
            .split('?')
            .next()
            .unwrap_or("")
            .trim_end_matches('/');
        let parts: Vec<&str> = path.trim_start_matches("/v1/").split('/').collect();
        let mut s = self.lock();
        Some(match (req.method.as_str(), parts.as_slice()) {
            ("POST", ["files"]) => match multipart_file(req) {
                Some(content) => {
                    s.counters.uploads += 1;
                    s.next_id += 1;
                    let id = format!("file-mock{}", s.next_id);
                    let bytes = content.len();
                    s.files.insert(id.clone(), content);
                    (
                        200,
                        json!({"id": id, "object": "file", "bytes": bytes, "purpose": "batch", "filename": "input.jsonl", "created_at": unix_now()}).to_string(),
                    )
                }
                None => not_valid("no `file` part in the multipart body"),
            },
            ("GET", ["files", id, "content"]) => match s.files.get(*id) {
                Some(text) => {
                    let text = text.clone();
                    s.counters.downloads += 1;
                    (200, text)
                }
                None => (404, error_body("no such file")),
            },
            ("POST", ["batches"]) => {
                let body = req.json();
                let Some(file) = body.get("input_file_id").and_then(Value::as_str) else {
                    return Some(not_valid("`input_file_id` is missing"));
                };
                let Some(text) = s.files.get(file).cloned() else {
                    return Some((404, error_body("no such input file")));
                };
                let lines: Vec<Value> = text
                    .lines()
                    .filter_map(|l| serde_json::from_str(l).ok())
                    .collect();
                s.counters.jobs_created += 1;
                s.counters.lines_per_job.push(lines.len());
                s.next_id += 1;
                let ending = s.endings.pop_front().unwrap_or(Ending::Complete);
                let job = Job {
                    id: format!("batch_mock{}", s.next_id),
                    input_file_id: file.to_string(),
                    lines,
                    created: Instant::now(),
                    created_at: unix_now(),
                    delay: s.delay,
                    ending,
                    cancelled: false,
                    ended: None,
                };
                let v = describe(&job);
                s.jobs.push(job);
                (200, v.to_string())
            }
            ("GET", ["batches"]) => {
                s.counters.lists += 1;
                let data: Vec<Value> = s.jobs.iter().rev().map(describe).collect();
                (
                    200,
                    json!({"object": "list", "data": data, "has_more": false}).to_string(),
                )
            }
            ("GET", ["batches", id]) => {
                s.counters.retrieves += 1;
                let inner = &mut *s;
                match inner.jobs.iter_mut().find(|j| j.id == *id) {
                    Some(job) => {
                        settle(job, &mut inner.files, &mut inner.next_id, rules);
                        (200, describe(job).to_string())
                    }
                    None => (404, error_body("no such batch")),
                }
            }
            ("POST", ["batches", id, "cancel"]) => {
                s.counters.cancels += 1;
                match s.jobs.iter_mut().find(|j| j.id == *id) {
                    Some(job) => {
                        job.cancelled = true;
                        (200, describe(job).to_string())
                    }
                    None => (404, error_body("no such batch")),
                }
            }
            _ => return None,
        })
    }
}

fn error_body(message: &str) -> String {
    json!({"error": {"message": message, "type": "invalid_request_error"}}).to_string()
}

fn not_valid(message: &str) -> (u16, String) {
    (400, error_body(message))
}

/// The `file` part of a multipart body.
fn multipart_file(req: &Recorded) -> Option<String> {
    let boundary = req
        .header("content-type")?
        .split("boundary=")
        .nth(1)?
        .trim_matches('"')
        .to_string();
    let delimiter = format!("--{boundary}");
    req.body.split(delimiter.as_str()).find_map(|part| {
        let (head, body) = part.split_once("\r\n\r\n")?;
        head.contains("name=\"file\"")
            .then(|| body.strip_suffix("\r\n").unwrap_or(body).to_string())
    })
}

/// Ends `job` when its time has come: answers its lines into files.
fn settle(
    job: &mut Job,
    files: &mut HashMap<String, String>,
    next_id: &mut usize,
    rules: &Mutex<Vec<(String, Behavior)>>,
) {
    if job.ended.is_some() {
        return;
    }
    let (status, answered) = if job.cancelled {
        ("cancelled", 0)
    } else if let Ending::Fail(_) = job.ending {
        job.ended = Some(Ended {
            status: "failed".into(),
            output: None,
            error: None,
            done: 0,
            failed: 0,
            at: unix_now(),
        });
        return;
    } else if job.created.elapsed() < job.delay {
        return;
    } else {
        match job.ending {
            Ending::Expire(n) => ("expired", n),
            _ => ("completed", job.lines.len()),
        }
    };
    let (mut out, mut err) = (String::new(), String::new());
    let (mut done, mut failed) = (0, 0);
    for (k, line) in job.lines.iter().enumerate() {
        let custom_id = line.get("custom_id").cloned().unwrap_or(Value::Null);
        let rid = format!("batch_req_{}_{k}", job.id);
        if k >= answered {
            let code = if status == "cancelled" {
                "batch_cancelled"
            } else {
                "batch_expired"
            };
            err.push_str(&format!(
                "{}\n",
                json!({"id": rid, "custom_id": custom_id, "response": null,
                       "error": {"code": code, "message": "This request could not be executed before the job ended."}})
            ));
            continue;
        }
        let body = line.get("body").cloned().unwrap_or(Value::Null);
        let (code, reply) = match rule_for(rules, &body) {
            Some(Behavior::Status { status, body, .. }) => (
                status,
                serde_json::from_str(&body).unwrap_or(Value::String(body)),
            ),
            Some(Behavior::Body(b)) => (200, serde_json::from_str(&b).unwrap_or(Value::String(b))),
            Some(Behavior::Reply(content)) => (
                200,
                serde_json::from_str(&completion(&body, &content)).expect("a completion is JSON"),
            ),
            _ => (
                200,
                serde_json::from_str(&echo(&body)).expect("the echo is JSON"),
            ),
        };
        let text = json!({"id": rid, "custom_id": custom_id,
                          "response": {"status_code": code, "request_id": rid, "body": reply},
                          "error": null})
        .to_string();
        if (200..300).contains(&code) {
            done += 1;
            out.push_str(&text);
            out.push('\n');
        } else {
            failed += 1;
            err.push_str(&text);
            err.push('\n');
        }
    }
    let mut file = |text: String| {
        (!text.is_empty()).then(|| {
            *next_id += 1;
            let id = format!("file-mock{next_id}");
            files.insert(id.clone(), text);
            id
        })
    };
    let output = file(out);
    let error = file(err);
    job.ended = Some(Ended {
        status: status.into(),
        output,
        error,
        done,
        failed,
        at: unix_now(),
    });
}

/// The job as `GET /v1/batches/{id}` describes it.
fn describe(job: &Job) -> Value {
    let total = job.lines.len() as u64;
    let (status, output, error, done, failed, ended_at) = match &job.ended {
        Some(e) => (
            e.status.clone(),
            e.output.clone(),
            e.error.clone(),
            e.done,
            e.failed,
            Some(e.at),
        ),
        None if job.cancelled => ("cancelling".into(), None, None, 0, 0, None),
        None => {
            // Progress in proportion to the time gone, as a provider reports it.
            let part = if job.delay.is_zero() {
                1.0
            } else {
                (job.created.elapsed().as_secs_f64() / job.delay.as_secs_f64()).min(1.0)
            };
            let status = if job.created.elapsed() < Duration::from_millis(1) {
                "validating"
            } else {
                "in_progress"
            };
            (
                status.into(),
                None,
                None,
                (total as f64 * part * 0.9) as u64,
                0,
                None,
            )
        }
    };
    let errors = match &job.ending {
        Ending::Fail(m) if status == "failed" => {
            json!({"object": "list", "data": [{"code": "invalid_request", "message": m, "line": null}]})
        }
        _ => Value::Null,
    };
    let mut v = json!({
        "id": job.id,
        "object": "batch",
        "endpoint": "/v1/chat/completions",
        "errors": errors,
        "input_file_id": job.input_file_id,
        "completion_window": "24h",
        "status": status,
        "output_file_id": output,
        "error_file_id": error,
        "created_at": job.created_at,
        "request_counts": {"total": total, "completed": done, "failed": failed},
        "metadata": {},
    });
    if let Some(at) = ended_at {
        let key = match status.as_str() {
            "completed" => "completed_at",
            "expired" => "expired_at",
            "cancelled" => "cancelled_at",
            _ => "failed_at",
        };
        v[key] = json!(at);
    }
    v
}

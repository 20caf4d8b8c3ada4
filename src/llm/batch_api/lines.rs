//! The JSONL of the batch API: one request line per request
//! (`{"custom_id", "method", "url", "body"}`, the body exactly as the
//! synchronous client sends it), input files split by the provider's count
//! and size limits, and the result lines of the output and error files
//! (`{"custom_id", "response": {"status_code", "body"}, "error"}`).

use serde_json::{Value, json};
use std::collections::HashMap;

/// The request line for `body` under `custom_id`.
pub fn request_line(custom_id: &str, body: &Value) -> String {
    json!({
        "custom_id": custom_id,
        "method": "POST",
        "url": "/v1/chat/completions",
        "body": body,
    })
    .to_string()
}

/// Request lines (each with its request index) cut into input files.
#[derive(Debug, Default)]
pub struct Split {
    pub files: Vec<Vec<(usize, String)>>,
    /// Lines longer than a whole file may be: index and length.
    pub too_big: Vec<(usize, usize)>,
}

/// Splits `lines` (each an index and its request line) into input files of
/// at most `max_requests` lines and `max_bytes` bytes (newlines counted), in
/// order.
pub fn split(lines: Vec<(usize, String)>, max_requests: usize, max_bytes: usize) -> Split {
    let mut files: Vec<Vec<(usize, String)>> = Vec::new();
    let mut too_big = Vec::new();
    let mut bytes = 0;
    for (i, line) in lines {
        let len = line.len() + 1;
        if len > max_bytes {
            too_big.push((i, len));
            continue;
        }
        let full = files
            .last()
            .is_none_or(|f| f.len() >= max_requests.max(1) || bytes + len > max_bytes);
        if full {
            files.push(Vec::new());
            bytes = 0;
        }
        bytes += len;
        files.last_mut().expect("a file was pushed").push((i, line));
    }
    Split { files, too_big }
}

/// What the provider answered for one line.
#[derive(Debug, Clone, PartialEq)]
pub enum LineResult {
    /// The HTTP status and body the request got.
    Response { status: u16, body: Value },
    /// The line was not run: `batch_expired`, `batch_cancelled`, … and why.
    NotRun { code: String, message: String },
}

/// The result lines of an output or error file by `custom_id`. Lines that
/// are not JSON or carry no `custom_id` are skipped: their requests count as
/// unanswered and are asked again.
pub fn read_results(text: &str) -> HashMap<String, LineResult> {
    let mut out = HashMap::new();
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        let Ok(v) = serde_json::from_str::<Value>(line) else {
            continue;
        };
        let Some(id) = v.get("custom_id").and_then(Value::as_str) else {
            continue;
        };
        let result = match v.get("response").filter(|r| !r.is_null()) {
            Some(r) => LineResult::Response {
                status: r
                    .get("status_code")
                    .and_then(Value::as_u64)
                    .and_then(|s| u16::try_from(s).ok())
                    .unwrap_or(0),
                body: r.get("body").cloned().unwrap_or(Value::Null),
            },
            None => {
                let e = v.get("error").cloned().unwrap_or(Value::Null);
                let s = |k: &str| e.get(k).and_then(Value::as_str).unwrap_or("").to_string();
                LineResult::NotRun {
                    code: s("code"),
                    message: s("message"),
                }
            }
        };
        out.insert(id.to_string(), result);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_respect_both_limits_and_an_oversized_line_is_set_apart() {
        let lines: Vec<(usize, String)> = (0..7).map(|i| (i, "x".repeat(9))).collect();
        let s = split(lines.clone(), 3, 1000);
        assert_eq!(s.files.iter().map(Vec::len).collect::<Vec<_>>(), [3, 3, 1]);
        assert!(s.too_big.is_empty());
        let s = split(lines, 100, 25);
        assert_eq!(
            s.files.iter().map(Vec::len).collect::<Vec<_>>(),
            [2, 2, 2, 1]
        );
        let s = split(vec![(0, "a".into()), (1, "b".repeat(30))], 10, 20);
        assert_eq!((s.files.len(), s.too_big), (1, vec![(1, 31)]));
    }

    #[test]
    fn results_read_responses_and_lines_not_run() {
        let text = concat!(
            r#"{"id":"r1","custom_id":"a","response":{"status_code":200,"body":{"choices":[]}},"error":null}"#,
            "\n",
            r#"{"id":"r2","custom_id":"b","response":null,"error":{"code":"batch_expired","message":"late"}}"#,
            "\nnot json\n",
            r#"{"id":"r3","custom_id":"c","response":{"status_code":400,"body":{"error":{"message":"bad"}}}}"#,
        );
        let r = read_results(text);
        assert_eq!(r.len(), 3);
        assert!(matches!(&r["a"], LineResult::Response { status: 200, .. }));
        assert_eq!(
            r["b"],
            LineResult::NotRun {
                code: "batch_expired".into(),
                message: "late".into()
            }
        );
        assert!(matches!(&r["c"], LineResult::Response { status: 400, .. }));
        let line: Value = serde_json::from_str(&request_line("a", &json!({"model": "m"}))).unwrap();
        assert_eq!(line["url"], "/v1/chat/completions");
        assert_eq!(line["body"]["model"], "m");
    }
}

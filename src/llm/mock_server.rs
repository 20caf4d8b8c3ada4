//! The loopback test server: a real HTTP/1.1 chat-completions endpoint on
//! 127.0.0.1 (never any other address) for tests, benches and TUI demos.
//!
//! `POST /v1/chat/completions` answers with a proper `chat.completion` that
//! echoes the last user message (`"echo: ..."`), with usage. Knobs: a latency,
//! a script of behaviours for the next requests (500s, 429 with `Retry-After`,
//! hangs, truncated bodies, malformed JSON, any body), rules that pick a
//! behaviour by prompt content, and counters (requests, in flight, the most
//! in flight at once) plus the recorded requests for assertions.
//!
//! A request with `"stream": true` gets the echo as server-sent events
//! (chunked `text/event-stream`: a role chunk, the reasoning and then the
//! content a word a chunk, the finish chunk, the usage chunk when
//! `stream_options.include_usage` asks for it, `[DONE]`), whose chunks fold
//! back into exactly the non-streamed echo body. Stream knobs: a delay
//! between chunks, a stream dropped after N chunks (the connection closed
//! without the chunked body's end), a stream stalled after N chunks, and any
//! event-stream body.
//!
//! The batch API endpoints (`/v1/files`, `/v1/batches`) are in
//! [`super::mock_batch`], with their own knobs and counters.
//!
//! It runs on its own thread and runtime, so sync and async tests can use it
//! alike; dropping it stops it.

use super::mock_batch::{BatchCounters, BatchState};
use super::mock_chaos::{Chaos, ChaosState, FaultCounts};
pub use super::mock_reply::{Behavior, Recorded};
use super::mock_reply::{completion, echo, echo_chunks, rule_for};
use serde_json::Value;
use std::collections::VecDeque;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio_util::sync::CancellationToken;

#[derive(Default)]
struct State {
    latency: Mutex<Duration>,
    chunk_delay: Mutex<Duration>,
    script: Mutex<VecDeque<Behavior>>,
    rules: Mutex<Vec<(String, Behavior)>>,
    requests: AtomicUsize,
    in_flight: AtomicUsize,
    max_in_flight: AtomicUsize,
    recorded: Mutex<Vec<Recorded>>,
    batch: BatchState,
    chaos: Mutex<Option<Arc<ChaosState>>>,
}

/// A running loopback server.
pub struct MockServer {
    addr: SocketAddr,
    state: Arc<State>,
    stop: CancellationToken,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl MockServer {
    /// Starts a server on 127.0.0.1 with a free port, answering [`Behavior::Echo`].
    pub fn start() -> MockServer {
        let state = Arc::new(State::default());
        let stop = CancellationToken::new();
        let listener = std::net::TcpListener::bind(("127.0.0.1", 0)).expect("bind 127.0.0.1");
        listener
            .set_nonblocking(true)
            .expect("non-blocking listener");
        let addr = listener.local_addr().expect("local address");
        let (s, t) = (Arc::clone(&state), stop.clone());
        let thread = std::thread::Builder::new()
            .name("eaiw-mock-server".into())
            .spawn(move || {
                let rt = tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()
                    .expect("mock server runtime");
                rt.block_on(serve(listener, s, t));
            })
            .expect("mock server thread");
        MockServer {
            addr,
            state,
            stop,
            thread: Some(thread),
        }
    }

    /// `http://127.0.0.1:PORT/v1`, the `base_url` to configure.
    pub fn base_url(&self) -> String {
        format!("http://{}/v1", self.addr)
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Delay before every answer.
    pub fn set_latency(&self, latency: Duration) {
        *self.state.latency.lock().expect("latency lock") = latency;
    }

    /// Delay before each chunk of a streamed answer.
    pub fn set_chunk_delay(&self, delay: Duration) {
        *self.state.chunk_delay.lock().expect("chunk delay lock") = delay;
    }

    /// The next request (after earlier scripted ones) gets `behavior`.
    pub fn push(&self, behavior: Behavior) {
        self.state
            .script
            .lock()
            .expect("script lock")
            .push_back(behavior);
    }

    /// Requests whose last message contains `needle` always get `behavior`
    /// (checked before the script).
    pub fn when_prompt_contains(&self, needle: &str, behavior: Behavior) {
        self.state
            .rules
            .lock()
            .expect("rules lock")
            .push((needle.to_string(), behavior));
    }

    /// Drops the rules of [`MockServer::when_prompt_contains`].
    pub fn clear_rules(&self) {
        self.state.rules.lock().expect("rules lock").clear();
    }

    /// Requests that no rule or script decides draw their behaviour from
    /// `chaos` (instead of [`Behavior::Echo`]).
    pub fn set_chaos(&self, chaos: Chaos) {
        *self.state.chaos.lock().expect("chaos lock") = Some(Arc::new(ChaosState::new(chaos)));
    }

    /// What the chaos mix handed out so far (all zero without one).
    pub fn fault_counts(&self) -> FaultCounts {
        let chaos = self.state.chaos.lock().expect("chaos lock").clone();
        chaos.map(|c| c.counts()).unwrap_or_default()
    }

    /// Requests received so far.
    pub fn requests(&self) -> usize {
        self.state.requests.load(Ordering::SeqCst)
    }

    /// Requests being handled now.
    pub fn in_flight(&self) -> usize {
        self.state.in_flight.load(Ordering::SeqCst)
    }

    /// The most requests handled at once so far.
    pub fn max_in_flight(&self) -> usize {
        self.state.max_in_flight.load(Ordering::SeqCst)
    }

    /// Each batch job completes this long after its creation (default: at once).
    pub fn set_batch_delay(&self, delay: Duration) {
        self.state.batch.set_delay(delay);
    }

    /// The next batch job created expires (after the delay) with only its
    /// first `answered` lines answered.
    pub fn expire_next_batch(&self, answered: usize) {
        self.state.batch.expire_next(answered);
    }

    /// The next batch job created fails validation with `message`.
    pub fn fail_next_batch(&self, message: &str) {
        self.state.batch.fail_next(message);
    }

    /// What the batch endpoints saw so far.
    pub fn batch_counters(&self) -> BatchCounters {
        self.state.batch.counters()
    }

    /// Every request received (answered or not), in arrival order.
    pub fn recorded(&self) -> Vec<Recorded> {
        self.state.recorded.lock().expect("recorded lock").clone()
    }
}

impl Drop for MockServer {
    fn drop(&mut self) {
        self.stop.cancel();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

async fn serve(listener: std::net::TcpListener, state: Arc<State>, stop: CancellationToken) {
    let listener = TcpListener::from_std(listener).expect("tokio listener");
    loop {
        let accepted = tokio::select! {
            _ = stop.cancelled() => return,
            a = listener.accept() => a,
        };
        let Ok((stream, _)) = accepted else { continue };
        let _ = stream.set_nodelay(true);
        let (s, t) = (Arc::clone(&state), stop.clone());
        tokio::spawn(async move {
            tokio::select! {
                _ = t.cancelled() => {}
                _ = connection(stream, s) => {}
            }
        });
    }
}

/// Serves one keep-alive connection until the client closes it.
async fn connection(mut stream: TcpStream, state: Arc<State>) {
    let mut buf: Vec<u8> = Vec::new();
    loop {
        let Some(req) = read_request(&mut stream, &mut buf).await else {
            return;
        };
        state.requests.fetch_add(1, Ordering::SeqCst);
        let now = state.in_flight.fetch_add(1, Ordering::SeqCst) + 1;
        state.max_in_flight.fetch_max(now, Ordering::SeqCst);
        // Recorded on arrival, so a client that has its reply always finds its request here.
        state
            .recorded
            .lock()
            .expect("recorded lock")
            .push(req.clone());
        let keep = respond(&mut stream, &req, &state).await;
        state.in_flight.fetch_sub(1, Ordering::SeqCst);
        if !keep {
            return;
        }
    }
}

/// Reads one request (headers, then a `Content-Length` body); `None` at EOF.
async fn read_request(stream: &mut TcpStream, buf: &mut Vec<u8>) -> Option<Recorded> {
    let mut chunk = [0u8; 8192];
    let head_end = loop {
        if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break i;
        }
        let n = stream.read(&mut chunk).await.ok()?;
        if n == 0 {
            return None;
        }
        buf.extend_from_slice(&chunk[..n]);
    };
    let head = String::from_utf8_lossy(&buf[..head_end]).into_owned();
    let mut lines = head.split("\r\n");
    let mut first = lines.next()?.split_whitespace();
    let (method, path) = (first.next()?.to_string(), first.next()?.to_string());
    let headers: Vec<(String, String)> = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(n, v)| (n.trim().to_ascii_lowercase(), v.trim().to_string()))
        .collect();
    let len: usize = headers
        .iter()
        .find(|(n, _)| n == "content-length")
        .and_then(|(_, v)| v.parse().ok())
        .unwrap_or(0);
    let body_start = head_end + 4;
    while buf.len() < body_start + len {
        let n = stream.read(&mut chunk).await.ok()?;
        if n == 0 {
            return None;
        }
        buf.extend_from_slice(&chunk[..n]);
    }
    let body = String::from_utf8_lossy(&buf[body_start..body_start + len]).into_owned();
    buf.drain(..body_start + len);
    Some(Recorded {
        method,
        path,
        headers,
        body,
    })
}

fn pick(state: &State, req: &Recorded) -> Behavior {
    if let Some(b) = rule_for(&state.rules, &req.json()) {
        return b;
    }
    let scripted = state.script.lock().expect("script lock").pop_front();
    scripted.unwrap_or_else(|| {
        let chaos = state.chaos.lock().expect("chaos lock").clone();
        chaos.map_or(Behavior::Echo, |c| c.draw())
    })
}

/// Answers one request; false when the connection must close.
async fn respond(stream: &mut TcpStream, req: &Recorded, state: &State) -> bool {
    if let Some((status, body)) = state.batch.respond(req, &state.rules) {
        return write(stream, status, &body, None).await;
    }
    if req.method != "POST" || req.path.trim_end_matches('/') != "/v1/chat/completions" {
        let body = r#"{"error":{"message":"not found"}}"#;
        return write(stream, 404, body, None).await;
    }
    let json = req.json();
    let streamed = json.get("stream") == Some(&Value::Bool(true));
    let mut behavior = pick(state, req);
    if streamed {
        behavior = super::mock_chaos::for_stream(behavior);
    }
    if behavior == Behavior::Hang {
        // Wait for the client to give up (EOF or error), then close.
        return hold(stream).await;
    }
    let latency = *state.latency.lock().expect("latency lock");
    if !latency.is_zero() {
        tokio::time::sleep(latency).await;
    }
    let delay = *state.chunk_delay.lock().expect("chunk delay lock");
    match behavior {
        Behavior::Echo if streamed => sse_echo(stream, &json, delay, StreamEnd::Done).await,
        Behavior::Echo => write(stream, 200, &echo(&json), None).await,
        Behavior::StreamDropped { after } => {
            sse_echo(stream, &json, delay, StreamEnd::Drop(after)).await
        }
        Behavior::StreamStalled { after } => {
            sse_echo(stream, &json, delay, StreamEnd::Stall(after)).await
        }
        Behavior::Sse(b) => write_typed(stream, 200, "text/event-stream", &b, None).await,
        Behavior::Reply(content) => write(stream, 200, &completion(&json, &content), None).await,
        Behavior::Body(b) => write(stream, 200, &b, None).await,
        Behavior::Status {
            status,
            body,
            retry_after,
        } => {
            let body = body.replace("{authorization}", req.header("authorization").unwrap_or(""));
            write(stream, status, &body, retry_after.as_deref()).await
        }
        Behavior::Malformed => write(stream, 200, "{\"choices\": [{\"message\": oops", None).await,
        Behavior::Truncated => {
            let body = echo(&json);
            let head = format!(
                "HTTP/1.1 200 OK\r\ncontent-type: application/json\r\ncontent-length: {}\r\n\r\n",
                body.len()
            );
            let _ = stream.write_all(head.as_bytes()).await;
            let _ = stream.write_all(&body.as_bytes()[..body.len() / 2]).await;
            let _ = stream.shutdown().await;
            false
        }
        Behavior::Dropped => {
            let _ = stream.shutdown().await;
            false
        }
        Behavior::Hang => unreachable!("handled above"),
    }
}

/// Reads until the client closes the connection; then it closes too.
async fn hold(stream: &mut TcpStream) -> bool {
    let mut sink = [0u8; 1024];
    while matches!(stream.read(&mut sink).await, Ok(n) if n > 0) {}
    false
}

/// How a streamed echo ends.
#[derive(Clone, Copy)]
enum StreamEnd {
    /// Every chunk, then `[DONE]` and the chunked body's end.
    Done,
    /// After this many chunks the connection closes mid-body.
    Drop(usize),
    /// After this many chunks nothing more is sent.
    Stall(usize),
}

/// Writes the echo of `req` as a chunked event stream; false when the
/// connection must close.
async fn sse_echo(stream: &mut TcpStream, req: &Value, delay: Duration, end: StreamEnd) -> bool {
    let head = "HTTP/1.1 200 OK\r\ncontent-type: text/event-stream\r\ncache-control: no-cache\r\ntransfer-encoding: chunked\r\n\r\n";
    if stream.write_all(head.as_bytes()).await.is_err() {
        return false;
    }
    let mut events: Vec<String> = echo_chunks(req)
        .iter()
        .map(|c| format!("data: {c}\n\n"))
        .collect();
    events.push("data: [DONE]\n\n".into());
    for (i, event) in events.iter().enumerate() {
        match end {
            StreamEnd::Drop(n) if i == n => {
                let _ = stream.shutdown().await;
                return false;
            }
            StreamEnd::Stall(n) if i == n => return hold(stream).await,
            _ => {}
        }
        if !delay.is_zero() {
            tokio::time::sleep(delay).await;
        }
        let chunk = format!("{:x}\r\n{event}\r\n", event.len());
        if stream.write_all(chunk.as_bytes()).await.is_err() {
            return false;
        }
    }
    stream.write_all(b"0\r\n\r\n").await.is_ok()
}

async fn write(stream: &mut TcpStream, status: u16, body: &str, retry_after: Option<&str>) -> bool {
    write_typed(stream, status, "application/json", body, retry_after).await
}

async fn write_typed(
    stream: &mut TcpStream,
    status: u16,
    content_type: &str,
    body: &str,
    retry_after: Option<&str>,
) -> bool {
    let reason = match status {
        200 => "OK",
        401 => "Unauthorized",
        404 => "Not Found",
        429 => "Too Many Requests",
        500 => "Internal Server Error",
        503 => "Service Unavailable",
        _ => "Status",
    };
    let mut head = format!(
        "HTTP/1.1 {status} {reason}\r\ncontent-type: {content_type}\r\ncontent-length: {}\r\n",
        body.len()
    );
    if let Some(r) = retry_after {
        head.push_str(&format!("retry-after: {r}\r\n"));
    }
    head.push_str("\r\n");
    let mut out = head.into_bytes();
    out.extend_from_slice(body.as_bytes());
    stream.write_all(&out).await.is_ok()
}

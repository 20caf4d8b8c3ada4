//! A chat-completions response body as any server may send it.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = eaiw::llm::reply::parse_body(&text);
});

//! `eaiw.toml` provider configuration: unknown keys, secrets and bad values
//! are refused with a message, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = eaiw::llm::Config::parse(&text, std::path::Path::new("eaiw.toml"));
});

//! An outputs file (`[{"identifier", "llm_output"}]`) as a user or a tool
//! writes it: read with file and place in every error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = eaiw::task::outputs::parse_outputs(&text, "fuzz_outputs.json");
});

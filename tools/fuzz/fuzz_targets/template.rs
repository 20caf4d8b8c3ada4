//! Template files (front matter and body) as a user edits them.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let path = std::path::Path::new("templates/virtualhome/fuzz.md");
    if let Ok(t) = eaiw::template::Template::parse(path, &text) {
        let _ = t.variables();
    }
});

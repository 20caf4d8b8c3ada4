//! Model replies through every reader that is not a whole scorer: Python
//! literals, the VirtualHome TL formula reader, the lenient JSON repair, the
//! scaffold's reply reader and every post-processing step of every pair.
#![no_main]
use eaiw::data::Pair;
use eaiw::postprocess::Step;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = eaiw::py::literal::eval_literal(&text);
    let names = ["ON".to_string(), "open".to_string()];
    let acts = ["TOUCH".to_string()];
    let vocab = eaiw::task::vh_tl::TlVocab {
        predicates: &names,
        actions: &acts,
    };
    if let Ok(t) = eaiw::task::vh_tl::parse_tl(&text, &vocab) {
        let _ = t.primitives();
    }
    let _ = eaiw::task::lenient::repair_json(&text);
    let _ = eaiw::scaffold::reply::parse_reply(&text);
    for pair in Pair::all() {
        let _ = eaiw::postprocess::apply(&Step::ALL, pair, &text);
    }
});

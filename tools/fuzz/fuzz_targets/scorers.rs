//! A reply scored by the official scorer of one of the 8 pairs: the first
//! byte picks the pair, the next two an instance of it, the rest is the
//! reply. Reads the EAI data from the cache (`eaiw data fetch` first).
#![no_main]
use eaiw::data::{EaiData, Pair};
use eaiw::task::outputs::OutputEntry;
use eaiw::task::scorer::Scorer;
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

fn data() -> &'static EaiData {
    static DATA: OnceLock<EaiData> = OnceLock::new();
    DATA.get_or_init(|| EaiData::fetch_and_open().expect("the EAI data: run `eaiw data fetch`"))
}

fuzz_target!(|bytes: &[u8]| {
    let [p, hi, lo, reply @ ..] = bytes else {
        return;
    };
    let pairs: Vec<Pair> = Pair::all().into_iter().collect();
    let pair = pairs[*p as usize % pairs.len()];
    let Ok(set) = data().pair(pair) else {
        return;
    };
    let ids: Vec<String> = set.iter().map(|i| i.id.to_string()).collect();
    let id = &ids[(usize::from(*hi) << 8 | usize::from(*lo)) % ids.len()];
    let entry = OutputEntry {
        identifier: id.clone(),
        llm_output: Some(String::from_utf8_lossy(reply).into_owned()),
    };
    let _ = Scorer::new(data(), None).score(pair, &[entry]);
});

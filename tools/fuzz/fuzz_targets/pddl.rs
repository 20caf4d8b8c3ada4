//! PDDL and BDDL texts (domains, problems, transition-modeling replies): the
//! S-expression reader, both ASTs with their printers, the BDDL problem
//! reader, the action extractor and the logic-form matcher.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = eaiw::sexp::parse_all(&text);
    if let Ok(d) = eaiw::pddl::ast::Domain::parse(&text) {
        let _ = d.to_string();
    }
    if let Ok(p) = eaiw::pddl::ast::Problem::parse(&text) {
        let _ = p.to_string();
    }
    let _ = eaiw::data::bddl::Problem::parse(&text);
    let _ = eaiw::pddl::actions::extract_actions(&text);
    let _ = eaiw::task::logic_score::logic_match(&text, "(and (open ?o) (not (closed ?o)))");
});

//! The bounds eaiw puts on outside input so that no reply or file can make
//! scoring run for minutes or take gigabytes. The official evaluator has none
//! of these (it runs slowly or forever instead); what passes a limit is
//! scored as the official evaluator scores a reply it cannot parse, and the
//! instance's message says which limit it passed. Real replies stay far
//! below every limit (the largest in the parity and peer corpora is 4.5 KB
//! with 30 subgoals).
//!
//! Nesting limits live with their readers, where they mirror CPython's own:
//! `py::literal` (200 brackets, 2,992 signs), `task::logic_score`,
//! `task::vh_tl`, `sexp`.

/// The largest reply scored (256 KiB).
pub const MAX_REPLY_BYTES: usize = 256 * 1024;
/// The most subgoals a subgoal-decomposition reply may have: plan lines, and
/// primitives of the formula they form (each `and` conjunct is one).
pub const MAX_SUBGOALS: usize = 100;
/// The most search nodes of the VirtualHome subgoal search (each `or` of
/// candidate action sets branches it; a node holds a full state, ~150 KB).
pub const MAX_SEARCH_NODES: usize = 1_000;
/// The largest outputs file read (64 MiB; 342 real replies take under 2 MB).
pub const MAX_OUTPUTS_BYTES: u64 = 64 * 1024 * 1024;

/// The message for a reply over [`MAX_REPLY_BYTES`], `None` when it fits.
pub fn reply_too_large(reply: &str) -> Option<String> {
    (reply.len() > MAX_REPLY_BYTES).then(|| {
        format!(
            "the reply has {} bytes, over eaiw's limit of {MAX_REPLY_BYTES}: scored as unparseable",
            reply.len()
        )
    })
}

/// The message for a plan over [`MAX_SUBGOALS`], `None` when it fits.
pub fn too_many_subgoals(n: usize) -> Option<String> {
    (n > MAX_SUBGOALS).then(|| {
        format!(
            "the plan has {n} subgoals, over eaiw's limit of {MAX_SUBGOALS}: scored as unparseable"
        )
    })
}

//! The breadth-first search over the candidate action lists in the
//! simulator (`SubgoalRuntimeChecker.execute_subgoal_plan`), with the
//! official error analysis and the TL goal check on each finished branch.

use super::instance::SgInstance;
use super::result::SgError;
use super::translate::{Act, candidates};
use crate::sim::virtualhome::{
    ErrorCode, Rel, St, VhState, execute, parse_script_line, relabel_temporal_order_in,
};
use crate::task::limits::MAX_SEARCH_NODES;
use crate::task::vh_tl::{Prim, Tl, TlAction, TlState, eval_trajectory};
use std::collections::VecDeque;
use std::rc::Rc;

/// A TL state view of a simulator state.
struct View<'a> {
    inst: &'a SgInstance,
    state: &'a VhState,
}

impl View<'_> {
    fn object(&self, arg: &str) -> Option<u32> {
        let (name, id) = arg.rsplit_once('.')?;
        let id: u32 = id.parse().ok()?;
        (self.inst.id_to_name.get(&id).map(String::as_str) == Some(name)).then_some(id)
    }
}

impl TlState for View<'_> {
    fn holds(&self, p: &Prim) -> bool {
        let scene = &self.inst.scene;
        match p.args.as_slice() {
            [a] => {
                let Some(st) = St::parse(&p.name).filter(|s| s.name() == p.name) else {
                    return false;
                };
                let Some((name, id)) = a.rsplit_once('.') else {
                    return false;
                };
                let Ok(id) = id.parse::<u32>() else {
                    return false;
                };
                scene.class_name(id) == Some(name) && self.state.has_state(scene, id, st)
            }
            [a, b] => {
                let rel = match p.name.as_str() {
                    "ONTOP" => Rel::On,
                    "INSIDE" => Rel::Inside,
                    "BETWEEN" => Rel::Between,
                    "NEXT_TO" => Rel::Close,
                    "FACING" => Rel::Facing,
                    "HOLDS_RH" => Rel::HoldsRh,
                    "HOLDS_LH" => Rel::HoldsLh,
                    "SITTING" => Rel::Sitting,
                    _ => return false,
                };
                match (self.object(a), self.object(b)) {
                    (Some(f), Some(t)) => self.state.has(f, rel, t),
                    _ => false,
                }
            }
            _ => false,
        }
    }

    fn objects(&self) -> &[String] {
        &self.inst.objects
    }
}

/// A branch of the search: its state, actions, next subgoal, states so far and errors.
struct Node {
    state: VhState,
    actions: Vec<Act>,
    next: usize,
    history: Vec<Rc<VhState>>,
    errors: Vec<SgError>,
}

/// What the search found: whether any branch executed to the end, the
/// branches that reach the goal and the ones that fail, each with its errors.
pub(super) struct Search {
    pub(super) executable: bool,
    pub(super) feasible: Vec<(Vec<Act>, Vec<SgError>)>,
    pub(super) failed: Vec<(Vec<Act>, Vec<SgError>)>,
}

/// `SubgoalRuntimeChecker.execute_subgoal_plan`.
pub(super) fn search(inst: &SgInstance, subgoals: &[Tl], goal: &Tl) -> Result<Search, String> {
    let scene = &inst.scene;
    let c = scene.character();
    let mut out = Search {
        executable: false,
        feasible: Vec::new(),
        failed: Vec::new(),
    };
    let mut queue = VecDeque::new();
    queue.push_back(Node {
        state: scene.initial_state(),
        actions: Vec::new(),
        next: 0,
        history: vec![Rc::new(scene.initial_state())],
        errors: Vec::new(),
    });
    let mut nodes = 1usize;
    while let Some(mut node) = queue.pop_front() {
        if node.next == subgoals.len() {
            out.executable = true;
            let views: Vec<View> = node
                .history
                .iter()
                .map(|s| View { inst, state: s })
                .collect();
            let refs: Vec<&View> = views.iter().collect();
            let tl_actions: Vec<TlAction> = node.actions.iter().map(|a| a.tl.clone()).collect();
            if eval_trajectory(goal, &refs, &tl_actions) {
                out.feasible.push((node.actions, node.errors));
            } else {
                node.errors.push(SgError {
                    error_type: "GOAL_FAILED".into(),
                    subgoal: None,
                    action: None,
                    messages: vec!["Final goal not satisfied".into()],
                });
                out.failed.push((node.actions, node.errors));
            }
            continue;
        }
        let sub = &subgoals[node.next];
        let cands = candidates(sub, &node.state, c)?;
        if cands.is_empty() {
            node.next += 1;
            queue.push_back(node);
            continue;
        }
        for cand in cands {
            let mut state = node.state.clone();
            let mut errors = node.errors.clone();
            let mut done: Vec<Act> = Vec::new();
            let mut hist: Vec<Rc<VhState>> = Vec::new();
            let mut ok = true;
            for a in cand {
                let line =
                    parse_script_line(&a.line).map_err(|e| format!("ScriptParseException: {e}"))?;
                match execute(scene, &mut state, &line) {
                    Ok(_) => {
                        done.push(a);
                        hist.push(Rc::new(state.clone()));
                    }
                    Err(f) => {
                        if let Some(crash) = &f.official_crash {
                            return Err(crash.clone());
                        }
                        let states: Vec<&VhState> = node
                            .history
                            .iter()
                            .chain(hist.iter())
                            .map(|s| s.as_ref())
                            .collect();
                        let f =
                            relabel_temporal_order_in(scene, &states, f).map_err(str::to_string)?;
                        let code = f
                            .code
                            .ok_or_else(|| "AssertionError: Unknown error code None".to_string())?;
                        errors.push(SgError {
                            error_type: code.name().into(),
                            subgoal: Some(sub_str(sub)),
                            action: Some(a.line.clone()),
                            messages: f.messages,
                        });
                        if code != ErrorCode::AdditionalStep {
                            let mut seq = node.actions.clone();
                            seq.extend(done.iter().cloned());
                            out.failed.push((seq, errors.clone()));
                            ok = false;
                            break;
                        }
                    }
                }
            }
            if ok {
                nodes += 1;
                if nodes > MAX_SEARCH_NODES {
                    return Err(format!(
                        "the subgoal search passed eaiw's limit of {MAX_SEARCH_NODES} nodes: scored as unparseable"
                    ));
                }
                let mut actions = node.actions.clone();
                actions.extend(done);
                let mut history = node.history.clone();
                history.extend(hist);
                queue.push_back(Node {
                    state,
                    actions,
                    next: node.next + 1,
                    history,
                    errors,
                });
            }
        }
    }
    Ok(out)
}

fn sub_str(t: &Tl) -> String {
    match t {
        Tl::Prim(p) => p.to_string(),
        Tl::Not(x) => format!("Not({})", sub_str(x)),
        other => format!("{other:?}"),
    }
}

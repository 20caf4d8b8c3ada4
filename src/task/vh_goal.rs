//! VirtualHome goal interpretation: the official parse and scorer
//! (`virtualhome_eval/evaluation/goal_interpretation/scripts/evaluate_results.py`).
//!
//! Parse: drop `<|eot_id|>`, strip a leading ```` ```json ```` fence, strip,
//! delete newlines, turn every `'` into `"`, `json.loads`. A failed parse
//! skips the instance entirely (no FN for its gold goals). Predicted node and
//! edge goals resolve names through the seed-0 name map ([`super::vh_names`]);
//! unknown names are hallucinations and incomplete dicts format errors,
//! neither counted as FP. Action goals match case-insensitively against the
//! `A|B` alternatives of any gold entry, which is never consumed (TP can
//! exceed the gold count and FN go negative, as officially).

use super::metrics::prf_float;
use super::record::{InstanceRecord, ItemDiff, MatchStatus, Verdict};
use crate::data::VhGoal;
use crate::py::dynamic::{self, Raise};
use crate::py::{py_eq, round, strip, strip_chars};
use serde::Serialize;
use serde_json::{Value, json};

/// The micro-summed counters of the official scorer.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    pub tp_node: i64,
    pub fp_node: i64,
    pub fn_node: i64,
    pub tp_edge: i64,
    pub fp_edge: i64,
    pub fn_edge: i64,
    pub tp_action: i64,
    pub fp_action: i64,
    pub fn_action: i64,
    pub total_node: i64,
    pub total_edge: i64,
    pub total_action: i64,
    pub format_wrong_goals: i64,
    pub hallucination_goals: i64,
}

impl Counts {
    pub fn add(&mut self, o: &Counts) {
        self.tp_node += o.tp_node;
        self.fp_node += o.fp_node;
        self.fn_node += o.fn_node;
        self.tp_edge += o.tp_edge;
        self.fp_edge += o.fp_edge;
        self.fn_edge += o.fn_edge;
        self.tp_action += o.tp_action;
        self.fp_action += o.fp_action;
        self.fn_action += o.fn_action;
        self.total_node += o.total_node;
        self.total_edge += o.total_edge;
        self.total_action += o.total_action;
        self.format_wrong_goals += o.format_wrong_goals;
        self.hallucination_goals += o.hallucination_goals;
    }
}

/// The official parse: `Ok(json)` or `Err(message)` for a format error.
pub fn official_parse(reply: &str) -> Result<Value, String> {
    if let Some(why) = super::limits::reply_too_large(reply) {
        return Err(why);
    }
    let mut s = reply.replace("<|eot_id|>", "");
    if let Some(rest) = s.strip_prefix("```json") {
        s = strip_chars(rest, "`").to_string();
    }
    let s = strip(&s).replace('\n', "").replace('\'', "\"");
    serde_json::from_str(&s).map_err(|e| format!("json.loads failed: {e}"))
}

/// Scores one reply. `names` is the instance's name → id map; `Err` is the
/// exception that aborts the official run.
pub fn score(
    identifier: &str,
    gold: &VhGoal,
    names: &[(String, i64)],
    reply: &str,
) -> (InstanceRecord, Counts) {
    let gold = GoldSets::new(gold);
    let parsed = match official_parse(reply) {
        Ok(v) => v,
        Err(msg) => {
            let counts = Counts {
                format_wrong_goals: 1,
                ..Counts::default()
            };
            return (
                record(
                    identifier,
                    Verdict::FormatError,
                    Some(msg),
                    Vec::new(),
                    counts,
                ),
                counts,
            );
        }
    };
    match score_parsed(&gold, names, &parsed) {
        Ok((items, counts)) => {
            let rec = record(identifier, Verdict::Scored, None, items, counts);
            (rec, counts)
        }
        Err(raise) => (
            record(
                identifier,
                Verdict::Crash,
                Some(raise),
                Vec::new(),
                Counts::default(),
            ),
            Counts::default(),
        ),
    }
}

/// Scores an already parsed reply (also used for the lenient "would score").
pub fn score_value(
    gold: &VhGoal,
    names: &[(String, i64)],
    parsed: &Value,
) -> Result<Counts, Raise> {
    score_parsed(&GoldSets::new(gold), names, parsed).map(|(_, c)| c)
}

struct GoldSets {
    nodes: Vec<Value>,
    edges: Vec<Value>,
    actions: Vec<String>,
}

impl GoldSets {
    fn new(g: &VhGoal) -> Self {
        let nodes = g
            .nodes
            .iter()
            .map(|n| json!({"id": n.id, "class_name": n.class_name, "state": n.state}))
            .collect();
        let edges = g
            .edges
            .iter()
            .map(|e| json!({"from_id": e.from_id, "to_id": e.to_id, "relation_type": e.relation_type}))
            .collect();
        let mut actions: Vec<String> = Vec::new();
        for a in &g.actions {
            if !actions.contains(a) {
                actions.push(a.clone());
            }
        }
        GoldSets {
            nodes: dynamic::dedup(nodes),
            edges: dynamic::dedup(edges),
            actions,
        }
    }
}

fn show(v: &Value) -> String {
    v.to_string()
}

fn lookup(names: &[(String, i64)], name: &Value) -> Result<Option<i64>, Raise> {
    if !dynamic::is_hashable(name) {
        return Err("TypeError: unhashable type in name lookup".into());
    }
    Ok(match name {
        Value::String(s) => names.iter().find(|(n, _)| n == s).map(|(_, id)| *id),
        _ => None,
    })
}

fn score_parsed(
    gold: &GoldSets,
    names: &[(String, i64)],
    output: &Value,
) -> Result<(Vec<ItemDiff>, Counts), Raise> {
    let Value::Object(map) = output else {
        return Err("AttributeError: the parsed reply is not a dict ('.get')".into());
    };
    let list = |key: &str| -> Result<Vec<Value>, Raise> {
        match map.get(key) {
            None => Ok(Vec::new()),
            Some(v) => dynamic::iterate(v).map(dynamic::dedup),
        }
    };
    let (pred_nodes, pred_edges, pred_actions) = (
        list("node goals")?,
        list("edge goals")?,
        list("action goals")?,
    );
    let mut c = Counts::default();
    let mut items = Vec::new();
    let nodes = GoalKind::values("node", &["name", "state"], &gold.nodes).score(
        &pred_nodes,
        &mut c,
        &mut items,
        |g| {
            let name = dynamic::get(g, "name")?;
            let Some(id) = lookup(names, &name)? else {
                return Ok(Outcome::Hallucinated);
            };
            let indexed = json!({"id": id, "class_name": name, "state": dynamic::get(g, "state")?});
            Ok(Outcome::of(
                gold.nodes.iter().position(|x| py_eq(x, &indexed)),
            ))
        },
    )?;
    (c.tp_node, c.fp_node, c.fn_node, c.total_node) = nodes;
    let edges = GoalKind::values("edge", &["from_name", "to_name", "relation"], &gold.edges)
        .score(&pred_edges, &mut c, &mut items, |g| {
        let from = lookup(names, &dynamic::get(g, "from_name")?)?;
        let to = match from {
            Some(_) => lookup(names, &dynamic::get(g, "to_name")?)?,
            None => None,
        };
        let (Some(from), Some(to)) = (from, to) else {
            return Ok(Outcome::Hallucinated);
        };
        let indexed =
            json!({"from_id": from, "to_id": to, "relation_type": dynamic::get(g, "relation")?});
        Ok(Outcome::of(
            gold.edges.iter().position(|x| py_eq(x, &indexed)),
        ))
    })?;
    (c.tp_edge, c.fp_edge, c.fn_edge, c.total_edge) = edges;
    let actions = GoalKind {
        name: "action",
        keys: &["action"],
        gold: &gold.actions,
        same: |a, b| a == b,
        show: String::clone,
    }
    .score(&pred_actions, &mut c, &mut items, |g| {
        let Value::String(action) = dynamic::get(g, "action")? else {
            return Err("AttributeError: action goal `action` is not a str ('.upper')".into());
        };
        let action = action.to_uppercase();
        Ok(Outcome::of(gold.actions.iter().position(|alts| {
            alts.split('|').any(|a| a.to_uppercase() == action)
        })))
    })?;
    (c.tp_action, c.fp_action, c.fn_action, c.total_action) = actions;
    Ok((items, c))
}

/// What a predicted goal comes to once its names are resolved.
enum Outcome {
    /// A name the scene does not have (not counted as FP).
    Hallucinated,
    /// No gold goal equals it (FP).
    Missed,
    /// It equals the gold goal at this index (TP).
    Hit(usize),
}

impl Outcome {
    fn of(hit: Option<usize>) -> Outcome {
        hit.map_or(Outcome::Missed, Outcome::Hit)
    }
}

/// One kind of goal (node, edge, action) as the official loop scores it: the
/// keys a predicted goal must have, the gold goals, how two gold goals
/// compare and how one is shown in the diff.
struct GoalKind<'g, G> {
    name: &'static str,
    keys: &'static [&'static str],
    gold: &'g [G],
    same: fn(&G, &G) -> bool,
    show: fn(&G) -> String,
}

impl<'g> GoalKind<'g, Value> {
    /// A kind whose gold goals are dicts, compared as Python compares them.
    fn values(name: &'static str, keys: &'static [&'static str], gold: &'g [Value]) -> Self {
        GoalKind {
            name,
            keys,
            gold,
            same: py_eq,
            show,
        }
    }
}

impl<G> GoalKind<'_, G> {
    /// Scores `preds` (empty ones skipped, incomplete ones format errors),
    /// pushing their diff items and the unmatched gold goals' to `items` and
    /// counting format errors and hallucinations in `c`; returns this kind's
    /// official `(tp, fp, fn, total)`.
    fn score(
        &self,
        preds: &[Value],
        c: &mut Counts,
        items: &mut Vec<ItemDiff>,
        resolve: impl Fn(&Value) -> Result<Outcome, Raise>,
    ) -> Result<(i64, i64, i64, i64), Raise> {
        let (mut tp, mut fp, mut total) = (0i64, 0i64, 0i64);
        let mut matched: Vec<&G> = Vec::new();
        for g in preds {
            if dynamic::len(g)? == 0 {
                continue;
            }
            let mut complete = true;
            for key in self.keys {
                if !dynamic::contains(g, key)? {
                    complete = false;
                    break;
                }
            }
            let (status, category) = if !complete {
                c.format_wrong_goals += 1;
                total += 1;
                (MatchStatus::NotCounted, Some("format_error"))
            } else {
                match resolve(g)? {
                    Outcome::Hallucinated => {
                        c.hallucination_goals += 1;
                        (MatchStatus::NotCounted, Some("hallucination"))
                    }
                    Outcome::Missed => {
                        fp += 1;
                        (MatchStatus::FalsePositive, Some("wrong_goal"))
                    }
                    Outcome::Hit(i) => {
                        tp += 1;
                        matched.push(&self.gold[i]);
                        (MatchStatus::TruePositive, None)
                    }
                }
            };
            items.push(ItemDiff::new(self.name, show(g), status, category));
        }
        for g in self
            .gold
            .iter()
            .filter(|g| !matched.iter().any(|m| (self.same)(m, g)))
        {
            items.push(ItemDiff::new(
                self.name,
                (self.show)(g),
                MatchStatus::FalseNegative,
                Some("missing"),
            ));
        }
        Ok((tp, fp, self.gold.len() as i64 - tp, total + tp + fp))
    }
}

fn record(
    identifier: &str,
    verdict: Verdict,
    detail: Option<String>,
    items: Vec<ItemDiff>,
    c: Counts,
) -> InstanceRecord {
    let success = verdict == Verdict::Scored
        && c.fp_node + c.fp_edge + c.fp_action == 0
        && c.fn_node.max(0) + c.fn_edge.max(0) + c.fn_action.max(0) == 0
        && c.format_wrong_goals + c.hallucination_goals == 0;
    let mut errors = InstanceRecord::collect_errors(&items);
    if verdict == Verdict::FormatError {
        errors.insert(0, "format_error".into());
    }
    InstanceRecord {
        identifier: identifier.to_string(),
        success,
        verdict,
        errors,
        detail,
        items,
        counts: serde_json::to_value(c).unwrap_or(Value::Null),
        lenient: None,
        trace: None,
    }
}

/// The official `summary.json` for summed counters.
pub fn summary(c: &Counts) -> Value {
    let pct = |x: f64| round(100.0 * x, 4);
    let (np, nr, nf) = prf_float(c.tp_node, c.fp_node, c.fn_node);
    let (ep, er, ef) = prf_float(c.tp_edge, c.fp_edge, c.fn_edge);
    let (ap, ar, af) = prf_float(c.tp_action, c.fp_action, c.fn_action);
    let (lp, lr, lf) = prf_float(
        c.tp_node + c.tp_edge + c.tp_action,
        c.fp_node + c.fp_edge + c.fp_action,
        c.fn_node + c.fn_edge + c.fn_action,
    );
    json!({
        "node_precision": pct(np), "node_recall": pct(nr), "node_f1": pct(nf),
        "edge_precision": pct(ep), "edge_recall": pct(er), "edge_f1": pct(ef),
        "action_precision": pct(ap), "action_recall": pct(ar), "action_f1": pct(af),
        "all_precision": pct(lp), "all_recall": pct(lr), "all_f1": pct(lf),
    })
}

/// The rates the official code only logs.
pub fn diagnostics(c: &Counts) -> Value {
    let total = c.total_node + c.total_edge + c.total_action;
    let rate = |n: i64| {
        if total > 0 {
            n as f64 / total as f64
        } else {
            0.0
        }
    };
    json!({
        "format_wrong_goals": c.format_wrong_goals,
        "hallucination_goals": c.hallucination_goals,
        "total_goals": total,
        "format_wrong_rate": rate(c.format_wrong_goals),
        "hallucination_rate": rate(c.hallucination_goals),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{VhEdgeGoal, VhNodeGoal};

    fn gold() -> VhGoal {
        VhGoal {
            nodes: vec![VhNodeGoal {
                id: 1001,
                class_name: "washing_machine".into(),
                state: "ON".into(),
            }],
            edges: vec![VhEdgeGoal {
                from_id: 1002,
                relation_type: "ON".into(),
                to_id: 1001,
            }],
            actions: vec!["RINSE|WASH".into()],
        }
    }

    fn names() -> Vec<(String, i64)> {
        vec![("washing_machine".into(), 1001), ("soap".into(), 1002)]
    }

    #[test]
    fn perfect_reply_in_single_quotes_and_fence() {
        let reply = "```json\n{'node goals': [{'name': 'washing_machine', 'state': 'ON'}], 'edge goals': [{'from_name': 'soap', 'relation': 'ON', 'to_name': 'washing_machine'}], 'action goals': [{'action': 'wash'}]}\n```";
        let (rec, c) = score("27_2", &gold(), &names(), reply);
        assert_eq!(rec.verdict, Verdict::Scored);
        assert!(rec.success);
        assert_eq!((c.tp_node, c.tp_edge, c.tp_action), (1, 1, 1));
    }

    #[test]
    fn gold_actions_are_never_consumed() {
        let reply =
            r#"{"action goals": [{"action": "rinse"}, {"action": "RINSE"}, {"action": "WASH"}]}"#;
        let (_, c) = score("x", &gold(), &names(), reply);
        assert_eq!((c.tp_action, c.fn_action), (3, -2));
    }

    #[test]
    fn malformed_json_costs_nothing_and_lists_crash() {
        let (rec, c) = score("x", &gold(), &names(), "Sure! {\"node goals\": []}");
        assert_eq!(rec.verdict, Verdict::FormatError);
        assert_eq!(c.fn_node, 0);
        let (rec, _) = score("x", &gold(), &names(), "[1, 2]");
        assert_eq!(rec.verdict, Verdict::Crash);
    }

    #[test]
    fn hallucinated_and_incomplete_goals_are_not_false_positives() {
        let reply = r#"{"node goals": [{"name": "unicorn", "state": "ON"}, {"name": "soap"}]}"#;
        let (_, c) = score("x", &gold(), &names(), reply);
        assert_eq!(
            (c.fp_node, c.hallucination_goals, c.format_wrong_goals),
            (0, 1, 1)
        );
        assert_eq!(c.fn_node, 1);
    }
}

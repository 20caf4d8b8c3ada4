//! Transition modeling, both environments: the official scorer is the same
//! `virtualhome_eval/evaluation/transition_modeling/scripts/evaluate_results.py`.
//!
//! Parse: strip a leading ```` ```json ```` fence, strip, delete newlines,
//! `'`→`"`, `json.loads(...)["output"]`, falling back to the cleaned text; then
//! the `(:action …)` extractor. Per predicted action whose name the instance
//! asks for, precondition and effect are compared structurally
//! ([`super::logic_score`]) and counted per predicate category; other names are
//! hallucinations. The planner is run on the domain completed with the gold
//! actions the reply did not define; format errors get no planner attempt.

use super::logic_score::logic_match;
use super::record::{InstanceRecord, ItemDiff, MatchStatus, Verdict};
use crate::pddl::actions::{ActionText, complete_domain, extract_actions};
use crate::py::hash::{PySet, str_hash};
use crate::py::{PyNum, strip, strip_chars};
use serde_json::{Map, Value, json};
use std::collections::HashMap;
use std::time::Duration;

/// The official planner time limits (seconds): 100 VirtualHome, 200 BEHAVIOR.
pub fn planner_timeout(env: crate::data::Env) -> Duration {
    Duration::from_secs(match env {
        crate::data::Env::VirtualHome => 100,
        crate::data::Env::Behavior => 200,
    })
}

/// The six predicate categories in the official set literal's order.
pub const CATEGORIES: [&str; 6] = [
    "object_states",
    "object_affordance",
    "object_orientation",
    "spatial_relations",
    "non-spatial_relations",
    "object_tools",
];

/// What the scorer needs of the package for one environment.
#[derive(Debug, Clone)]
pub struct TmTables {
    pub pred2category: HashMap<String, String>,
    pub gold: Vec<ActionText>,
    pub domain_header: String,
}

/// The official parse: the extracted actions or the format-error reason.
pub fn official_parse(reply: &str) -> Result<Vec<ActionText>, String> {
    if let Some(why) = super::limits::reply_too_large(reply) {
        return Err(why);
    }
    let mut s = reply.to_string();
    if let Some(rest) = s.strip_prefix("```json") {
        s = strip_chars(rest, "`").to_string();
    }
    let s = strip(&s).replace('\n', "").replace('\'', "\"");
    let content = match serde_json::from_str::<Value>(&s) {
        Err(_) => Value::String(s),
        Ok(Value::Object(m)) if m.contains_key("output") => m["output"].clone(),
        Ok(v @ Value::String(_)) => v,
        Ok(v) => v,
    };
    match content {
        Value::String(text) => extract_actions(&text).map_err(|e| e.0),
        Value::Null => Err("FileNotFoundError: no content to extract actions from".into()),
        other => Err(format!(
            "TypeError: expected string, got {} for the action text",
            match other {
                Value::Object(_) => "dict",
                Value::Array(_) => "list",
                _ => "a number",
            }
        )),
    }
}

/// Counters of one instance: `[TP, FP, FN]` per category for preconditions
/// and effects, and the action counters.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TmCounts {
    pub precond: HashMap<String, [i64; 3]>,
    pub effect: HashMap<String, [i64; 3]>,
    pub hallucination_num: i64,
    pub total_predict_action_num: i64,
    pub format_wrong_num: i64,
}

/// One scored reply before planning.
#[derive(Debug, Clone)]
pub struct TmScored {
    pub record: InstanceRecord,
    pub counts: TmCounts,
    /// The completed domain to plan, absent for format errors and crashes.
    pub domain: Option<String>,
}

/// Scores one reply's predicates (the planner verdict is added by [`with_planner`]).
pub fn score(identifier: &str, gold_names: &[String], tables: &TmTables, reply: &str) -> TmScored {
    let mut record = InstanceRecord {
        identifier: identifier.to_string(),
        success: false,
        verdict: Verdict::Scored,
        errors: Vec::new(),
        detail: None,
        items: Vec::new(),
        counts: Value::Null,
        lenient: None,
        trace: None,
    };
    let actions = match official_parse(reply) {
        Ok(a) => a,
        Err(msg) => {
            record.verdict = Verdict::FormatError;
            record.errors = vec!["format_error".into()];
            record.detail = Some(msg);
            let counts = TmCounts {
                format_wrong_num: 1,
                ..TmCounts::default()
            };
            return TmScored {
                record,
                counts,
                domain: None,
            };
        }
    };
    let mut c = TmCounts::default();
    for a in &actions {
        c.total_predict_action_num += 1;
        if !gold_names.contains(&a.name) {
            c.hallucination_num += 1;
            record.items.push(ItemDiff::new(
                "action",
                a.name.clone(),
                MatchStatus::NotCounted,
                Some("hallucinated_action"),
            ));
            continue;
        }
        let Some(g) = tables.gold.iter().find(|g| g.name == a.name) else {
            record.verdict = Verdict::Crash;
            record.detail = Some(format!("KeyError: '{}' (no gold definition)", a.name));
            return TmScored {
                record,
                counts: TmCounts::default(),
                domain: None,
            };
        };
        for (part, pred, gold, table) in [
            (
                "precondition",
                &a.preconditions,
                &g.preconditions,
                &mut c.precond,
            ),
            ("effect", &a.effects, &g.effects, &mut c.effect),
        ] {
            let m = logic_match(pred, gold);
            let kind = format!("{part}:{}", a.name);
            if let Some(why) = &m.too_deep {
                record.detail = Some(format!(
                    "{kind}: {why}; the official comparison raises there and counts nothing"
                ));
            }
            for (names, slot, status) in [
                (&m.matched, 0, MatchStatus::TruePositive),
                (&m.unmatched_pred, 1, MatchStatus::FalsePositive),
                (&m.unmatched_gold, 2, MatchStatus::FalseNegative),
            ] {
                for p in names.iter().filter(|p| *p != "()") {
                    let Some(cat) = tables.pred2category.get(p) else {
                        if slot == 1 {
                            record.items.push(ItemDiff::new(
                                &kind,
                                p.clone(),
                                MatchStatus::NotCounted,
                                Some("unknown_predicate"),
                            ));
                            continue;
                        }
                        record.verdict = Verdict::Crash;
                        record.detail = Some(format!("KeyError: '{p}' (pred2category)"));
                        return TmScored {
                            record,
                            counts: TmCounts::default(),
                            domain: None,
                        };
                    };
                    table.entry(cat.clone()).or_insert([0; 3])[slot] += 1;
                    let category = match slot {
                        0 => None,
                        1 => Some("wrong_predicate"),
                        _ => Some("missing_predicate"),
                    };
                    record
                        .items
                        .push(ItemDiff::new(&kind, p.clone(), status, category));
                }
            }
        }
    }
    record.errors = InstanceRecord::collect_errors(&record.items);
    let domain = complete_domain(&tables.domain_header, &actions, &tables.gold);
    TmScored {
        record,
        counts: c,
        domain: Some(domain),
    }
}

/// Adds the planner verdict to a scored reply.
pub fn with_planner(s: &mut TmScored, solved: Option<bool>, detail: Option<String>) {
    if let Some(ok) = solved {
        s.record.success = ok;
        if !ok {
            s.record.errors.push("planner_failure".into());
            s.record.detail = detail;
        }
    }
    s.record.counts = json!({
        "precond_predicate_type_res": s.counts.precond,
        "effect_predicate_type_res": s.counts.effect,
        "hallucination_num": s.counts.hallucination_num,
        "total_predict_action_num": s.counts.total_predict_action_num,
        "format_wrong_num": s.counts.format_wrong_num,
        "planner_success": solved,
    });
}

/// The official summary over (counts, categories, planner success) of the
/// scored replies, or the exception that aborts the official run.
pub fn summary(
    items: &[(&TmCounts, &[String], Option<bool>)],
    responses: usize,
) -> Result<Value, String> {
    // Without a planner the planner fields are null, never guessed.
    let planned = items.iter().all(|(_, _, s)| s.is_some());
    let mut full: HashMap<&str, [i64; 3]> = HashMap::new();
    let mut success: HashMap<&str, [i64; 2]> = HashMap::new();
    let (mut halluc, mut total_pred) = (0, 0);
    for (c, cats, solved) in items {
        if c.format_wrong_num == 1 {
            continue;
        }
        halluc += c.hallucination_num;
        total_pred += c.total_predict_action_num;
        for cat in CATEGORIES {
            let slot = full.entry(cat).or_insert([0; 3]);
            for t in [&c.precond, &c.effect] {
                if let Some(v) = t.get(cat) {
                    for i in 0..3 {
                        slot[i] += v[i];
                    }
                }
            }
        }
        for cat in cats.iter() {
            if let Some(cat) = CATEGORIES.iter().find(|c| **c == cat.as_str()) {
                let s = success.entry(cat).or_insert([0; 2]);
                s[1] += 1;
                s[0] += solved.unwrap_or(false) as i64;
            }
        }
    }
    if responses == 0 {
        return Err("ZeroDivisionError: no responses".into());
    }
    if total_pred == 0 {
        let _ = halluc;
        return Err("ZeroDivisionError: hallucination rate over zero predicted actions".into());
    }
    let mut overall = [0i64; 3];
    for v in full.values() {
        for i in 0..3 {
            overall[i] += v[i];
        }
    }
    let prf = |v: [i64; 3]| -> Result<[PyNum; 3], String> {
        if v == [0, 0, 0] {
            return Err("KeyError: a reported category has no TP, FP or FN".into());
        }
        let (p, r, f) = super::metrics::prf_int_zero(v[0], v[1], v[2]);
        Ok([p.percent4(), r.percent4(), f.percent4()])
    };
    // Iteration order of `set(success_by_task_type_dict.keys())` under seed 0.
    let mut literal = PySet::new();
    for c in CATEGORIES {
        literal.add(str_hash(c), c);
    }
    let mut present = PySet::new();
    for (_, c) in literal.iter() {
        if success.get(c).is_some_and(|s| *s != [0, 0]) {
            present.add(str_hash(c), *c);
        }
    }
    let mut out = Map::new();
    let (mut ts, mut ta) = (0, 0);
    for (_, c) in present.iter() {
        let [p, r, f] = prf(full[c])?;
        let s = success[c];
        ts += s[0];
        ta += s[1];
        out.insert(
            c.to_string(),
            json!({"precision": p, "recall": r, "f1": f,
                   "planner_success_rate": planned.then(|| PyNum::Float(s[0] as f64 / s[1] as f64).percent4())}),
        );
    }
    let [p, r, f] = prf(overall)?;
    let rate = PyNum::ratio_or_int_zero(ts as f64, ta as f64).percent4();
    out.insert(
        "overall".into(),
        json!({"precision": p, "recall": r, "f1": f, "planner_success_rate": planned.then_some(rate)}),
    );
    Ok(Value::Object(out))
}

/// Reads the tables of one environment from the package.
pub fn tables(
    data: &crate::data::EaiData,
    env: crate::data::Env,
) -> Result<TmTables, crate::data::DataError> {
    let dir = match env {
        crate::data::Env::VirtualHome => "virtualhome",
        crate::data::Env::Behavior => "behavior",
    };
    let pred2category = data.package().read_json(&format!(
        "virtualhome_eval/resources/{dir}/predicates_category.json"
    ))?;
    let gold = data
        .gold_actions(env)?
        .into_iter()
        .map(|g| ActionText {
            name: g.action_name,
            parameters: g.action_parameters,
            preconditions: g.action_preconditions,
            effects: g.action_effects,
        })
        .collect();
    Ok(TmTables {
        pred2category,
        gold,
        domain_header: data.domain_pddl(env)?,
    })
}

/// `success_task.json` of one environment: the identifiers the scorer knows.
pub fn success_ids(
    data: &crate::data::EaiData,
    env: crate::data::Env,
) -> Result<Vec<String>, crate::data::DataError> {
    let dir = match env {
        crate::data::Env::VirtualHome => "virtualhome",
        crate::data::Env::Behavior => "behavior",
    };
    data.package().read_json(&format!(
        "virtualhome_eval/resources/{dir}/success_task.json"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tables() -> TmTables {
        TmTables {
            pred2category: [
                ("open", "object_states"),
                ("closed", "object_states"),
                ("next_to", "spatial_relations"),
            ]
            .into_iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect(),
            gold: vec![ActionText {
                name: "open".into(),
                parameters: "(?c - character ?o - object)".into(),
                preconditions: "(and (closed ?o) (next_to ?c ?o))".into(),
                effects: "(and (open ?o) (not (closed ?o)))".into(),
            }],
            domain_header: "(define (domain d)".into(),
        }
    }

    #[test]
    fn parse_accepts_json_raw_pddl_and_rejects_non_text() {
        let pddl = "(:action open :parameters (?c - character ?o - object) :precondition (and (closed ?o)) :effect (open ?o))";
        let json = serde_json::json!({ "output": pddl }).to_string();
        assert_eq!(
            official_parse(&format!("```json\n{json}\n```"))
                .unwrap()
                .len(),
            1
        );
        assert_eq!(official_parse(pddl).unwrap().len(), 1);
        assert!(official_parse(r#"{"answer": "x"}"#).is_err());
        assert!(official_parse("null").is_err());
        assert_eq!(official_parse("I cannot help").unwrap(), vec![]);
    }

    #[test]
    fn counts_per_category_and_hallucinations() {
        let reply = "(:action open :parameters (?c - character ?o - object) :precondition (and (closed ?o) (is_happy ?o)) :effect (and (open ?o) (not (closed ?o)))) (:action fly :parameters () :precondition () :effect ())";
        let s = score("x", &["open".to_string()], &tables(), reply);
        assert_eq!(s.counts.hallucination_num, 1);
        assert_eq!(s.counts.total_predict_action_num, 2);
        assert_eq!(s.counts.precond["object_states"], [1, 0, 0]);
        assert_eq!(s.counts.precond["spatial_relations"], [0, 0, 1]);
        assert_eq!(s.counts.effect["object_states"], [2, 0, 0]);
        assert!(
            s.record
                .items
                .iter()
                .any(|i| i.category.as_deref() == Some("unknown_predicate"))
        );
        let domain = s.domain.unwrap();
        assert!(domain.contains("(:action fly") && domain.ends_with(')'));
    }

    #[test]
    fn summary_crashes_where_the_official_code_does() {
        let empty = TmCounts::default();
        let cats = vec!["object_states".to_string()];
        let err = summary(&[(&empty, &cats, Some(true))], 1).unwrap_err();
        assert!(err.starts_with("ZeroDivisionError"));
        let s = score(
            "x",
            &["open".to_string()],
            &tables(),
            "(:action open :parameters (?c - character ?o - object) :precondition (and (closed ?o) (next_to ?c ?o)) :effect (and (open ?o) (not (closed ?o))))",
        );
        let m = summary(&[(&s.counts, &cats, Some(true))], 1).unwrap();
        assert_eq!(m["object_states"]["planner_success_rate"], 100.0);
        assert_eq!(m["overall"]["f1"], 100.0);
    }
}

//! `eaiw instances`: the dev instances of one pair, as a table or JSON.

use super::{Failure, InstancesArgs};
use crate::data::{EaiData, Instance, InstanceData, Pair};
use serde_json::json;
use std::io::Write;

pub fn run(args: &InstancesArgs, out: &mut impl Write) -> Result<(), Failure> {
    let pair = Pair::new(args.pair.env, args.pair.task);
    let data = EaiData::open_cached()?;
    let set = data.pair(pair)?;
    if args.json {
        let list: Vec<_> = set
            .iter()
            .map(|i| {
                json!({
                    "identifier": i.id.to_string(),
                    "package_identifier": i.id.package_form(pair.task),
                    "task_name": i.task_name,
                    "instruction": i.instruction,
                    "truth": truth_summary(i),
                    "has_official_prompt": i.official_prompt.is_some(),
                })
            })
            .collect();
        let doc =
            json!({"env": pair.env, "task": pair.task, "count": set.len(), "instances": list});
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
        return Ok(());
    }
    let id_width = set
        .iter()
        .map(|i| i.id.to_string().len())
        .max()
        .unwrap_or(10);
    let task_width = set.iter().map(|i| i.task_name.len()).max().unwrap_or(4);
    writeln!(
        out,
        "{:id_width$}  {:task_width$}  GROUND TRUTH",
        "IDENTIFIER", "TASK"
    )?;
    for i in set.iter() {
        writeln!(
            out,
            "{:id_width$}  {:task_width$}  {}",
            i.id.to_string(),
            i.task_name,
            truth_summary(i)
        )?;
    }
    writeln!(out, "{} instances ({pair})", set.len())?;
    Ok(())
}

/// A one-line description of what an instance is scored against.
pub fn truth_summary(i: &Instance) -> String {
    let plural = |n: usize, word: &str| format!("{n} {word}{}", if n == 1 { "" } else { "s" });
    match &i.data {
        InstanceData::VirtualhomeGoalInterpretation(s)
        | InstanceData::VirtualhomeSubgoalDecomposition(s)
        | InstanceData::VirtualhomeActionSequencing(s) => format!(
            "{}, {}, {}",
            plural(s.goal.nodes.len(), "node goal"),
            plural(s.goal.edges.len(), "edge goal"),
            plural(s.goal.actions.len(), "action goal")
        ),
        InstanceData::VirtualhomeTransitionModeling { transition: t, .. } => {
            format!("actions: {}", t.gold_actions.join(", "))
        }
        InstanceData::BehaviorGoalInterpretation(g) => {
            let options: usize = g.goal_options.iter().map(Vec::len).product();
            format!(
                "{}, {}",
                plural(g.goal_options.len(), "goal"),
                plural(options, "ground option")
            )
        }
        InstanceData::BehaviorSubgoalDecomposition(s) => format!(
            "{}, {} true initially",
            plural(s.initial_check.subgoals.len(), "goal"),
            s.initial_check
                .subgoal_success
                .iter()
                .filter(|&&b| b)
                .count()
        ),
        InstanceData::BehaviorActionSequencing(a) => format!(
            "{}, human plan of {}",
            plural(a.bddl.goal_condition.len(), "goal"),
            plural(a.human_actions.len(), "action")
        ),
        InstanceData::BehaviorTransitionModeling(t) => {
            format!("actions: {}", t.gold_actions.join(", "))
        }
    }
}

//! A readable, plain-text layout of one instance: its inputs and ground truth.
//! The CLI's `show` prints it; the TUI shows it in its detail pane.

use super::{Bddl, GraphNode, Instance, InstanceData, Pair, VhScene, VhScript};

/// Appends `s` as a titled section.
fn section(out: &mut String, title: &str) {
    out.push('\n');
    out.push_str(title);
    out.push('\n');
}

fn line(out: &mut String, text: impl AsRef<str>) {
    out.push_str("  ");
    out.push_str(text.as_ref());
    out.push('\n');
}

fn none_or<T>(out: &mut String, items: &[T], f: impl Fn(&T) -> String) {
    nested_none_or(out, "", items, f);
}

/// Lists `items` one per line under `indent`, or says `(none)`.
fn nested_none_or<T>(out: &mut String, indent: &str, items: &[T], f: impl Fn(&T) -> String) {
    if items.is_empty() {
        line(out, format!("{indent}(none)"));
    }
    for item in items {
        line(out, format!("{indent}{}", f(item)));
    }
}

/// The readable layout of one instance.
pub fn render(out: &mut String, pair: Pair, inst: &Instance, scene: Option<&VhScene>) {
    out.push_str(&format!(
        "{}  ·  {}  ·  {}\n",
        inst.id, pair, inst.task_name
    ));
    section(out, "Instruction");
    line(out, &inst.instruction);
    match &inst.data {
        InstanceData::VirtualhomeGoalInterpretation(s) => {
            vh_inputs(out, scene);
            vh_goals(out, s, scene);
        }
        InstanceData::VirtualhomeSubgoalDecomposition(s) => {
            vh_inputs(out, scene);
            vh_goals(out, s, scene);
            section(out, "LTL goal (tl_goal)");
            line(out, s.tl_goal.as_deref().unwrap_or("(none)"));
        }
        InstanceData::VirtualhomeActionSequencing(s) => {
            vh_inputs(out, scene);
            vh_goals(out, s, scene);
            vh_program(out, s);
        }
        InstanceData::VirtualhomeTransitionModeling {
            script: s,
            transition: t,
        } => {
            vh_goals(out, s, scene);
            section(out, "Gold actions (id2action)");
            line(out, t.gold_actions.join(", "));
            section(out, "Scored predicate categories");
            line(out, t.categories.join(", "));
            section(out, "PDDL problem");
            indented(out, &t.problem_pddl);
        }
        InstanceData::BehaviorGoalInterpretation(g) => {
            section(out, "Objects (possible unary states)");
            none_or(out, &g.objects, |o| {
                format!("{:28} {}", o.name, o.states.join(", "))
            });
            section(out, "Initial state");
            none_or(out, &g.initial, |l| l.to_string());
            section(
                out,
                "Ground-truth goals (each conjunct: its ground options)",
            );
            for (k, options) in g.goal_options.iter().enumerate() {
                let shown = options.iter().take(3);
                for (j, option) in shown.enumerate() {
                    let lits: Vec<String> = option.iter().map(|l| l.to_string()).collect();
                    let tag = if options.len() == 1 {
                        format!("{:>3}.", k + 1)
                    } else if j == 0 {
                        format!("{:>3}. one of {}:", k + 1, options.len())
                    } else {
                        "        or".to_string()
                    };
                    line(out, format!("{tag} {}", lits.join(" ")));
                }
                if options.len() > 3 {
                    line(out, format!("        … {} more options", options.len() - 3));
                }
            }
        }
        InstanceData::BehaviorActionSequencing(a) => {
            line(out, format!("scene: {}", a.scene_id));
            bddl_summary(out, &a.bddl);
            section(
                out,
                &format!(
                    "Human action annotation ({} actions)",
                    a.human_actions.len()
                ),
            );
            for (n, act) in a.human_actions.iter().enumerate() {
                line(out, format!("{:>3}. {} {}", n + 1, act.action, act.object));
            }
        }
        InstanceData::BehaviorSubgoalDecomposition(s) => {
            line(out, format!("scene: {}", s.scene_id));
            bddl_summary(out, &s.bddl);
            section(
                out,
                "Official goal check of the initial state (error_list_dict)",
            );
            for (g, ok) in s
                .initial_check
                .subgoals
                .iter()
                .zip(&s.initial_check.subgoal_success)
            {
                line(
                    out,
                    format!("[{}] {}", if *ok { "x" } else { " " }, g.join(" ")),
                );
            }
        }
        InstanceData::BehaviorTransitionModeling(t) => {
            section(out, "Gold actions (id2action)");
            line(out, t.gold_actions.join(", "));
            section(out, "Scored predicate categories");
            line(out, t.categories.join(", "));
            section(out, &format!("Gold plan ({} steps)", t.gold_plan.len()));
            for (n, step) in t.gold_plan.iter().enumerate() {
                line(out, format!("{:>3}. {step}", n + 1));
            }
            section(out, "PDDL problem (as shown to the model)");
            indented(out, &t.problem_pddl);
        }
    }
    if inst.official_prompt.is_none() {
        section(out, "Official prompt");
        line(
            out,
            "(the package ships no pre-generated prompt for this pair)",
        );
    }
}

fn indented(out: &mut String, text: &str) {
    for l in text.lines() {
        line(out, l);
    }
}

/// Appends the organizers' prompt (system and user parts), if the package has one.
pub fn render_prompt(out: &mut String, inst: &Instance) {
    if let Some(p) = &inst.official_prompt {
        if let Some(system) = &p.system {
            section(out, "Official prompt: system");
            indented(out, system);
        }
        section(out, "Official prompt: user");
        indented(out, &p.user);
    }
}

fn node_label(node: &GraphNode) -> String {
    format!("{}.{}", node.class_name, node.id)
}

fn name_of(scene: Option<&VhScene>, id: u32) -> String {
    scene
        .and_then(|s| s.initial.node(id))
        .map(node_label)
        .unwrap_or_else(|| format!("?.{id}"))
}

fn vh_inputs(out: &mut String, scene: Option<&VhScene>) {
    let Some(scene) = scene else { return };
    let ids = scene.relevant_ids();
    section(out, "Relevant objects (initial states; properties)");
    for &id in &ids {
        if let Some(n) = scene.initial.node(id) {
            line(
                out,
                format!(
                    "{:28} [{}]  {}",
                    node_label(n),
                    n.states.join(", "),
                    n.properties.join(", ")
                ),
            );
        }
    }
    section(out, "Initial relations among them");
    let edges: Vec<_> = scene.initial_edges_among(&ids).collect();
    none_or(out, &edges, |e| {
        format!(
            "{} {} {}",
            name_of(Some(scene), e.from_id),
            e.relation_type,
            name_of(Some(scene), e.to_id)
        )
    });
}

fn vh_goals(out: &mut String, s: &VhScript, scene: Option<&VhScene>) {
    section(out, "Ground truth");
    line(out, "node goals:");
    nested_none_or(out, "  ", &s.goal.nodes, |g| {
        format!("{}.{} is {}", g.class_name, g.id, g.state)
    });
    line(out, "edge goals:");
    nested_none_or(out, "  ", &s.goal.edges, |g| {
        format!(
            "{} {} {}",
            name_of(scene, g.from_id),
            g.relation_type,
            name_of(scene, g.to_id)
        )
    });
    line(out, "action goals:");
    nested_none_or(out, "  ", &s.goal.actions, |a| a.clone());
}

fn vh_program(out: &mut String, s: &VhScript) {
    section(out, &format!("Human program ({} steps)", s.program.len()));
    for (n, step) in s.program.iter().enumerate() {
        line(out, format!("{:>3}. {step}", n + 1));
    }
}

fn bddl_summary(out: &mut String, bddl: &Bddl) {
    section(out, "Initial state (BDDL :init)");
    none_or(out, &bddl.initial_condition, |t| t.join(" "));
    section(out, "Goal (BDDL :goal, top-level terms)");
    none_or(out, &bddl.goal_condition, |t| t.join(" "));
    line(
        out,
        format!("({} ground goal options)", bddl.goal_options.len()),
    );
}

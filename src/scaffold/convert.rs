//! PDDL plan steps → EAI actions, and the EAI output text the official
//! evaluators read. VirtualHome: `(putback soap_1002 washing_machine_1001)`
//! → `"PUTBACK": ["soap", 1002, "washing_machine", 1001]` in one JSON-like
//! object (duplicate keys, as the official parser expects; a zero-argument
//! action is written `[ ]`, since the official pattern drops `[]`).
//! BEHAVIOR: `(right_place_inside apple_n_01_1 fridge_n_01_1)` →
//! `{"action": "RIGHT_PLACE_INSIDE", "object": "fridge_97"}`: agent
//! arguments are dropped and a place / transfer action names only its target.

use super::EaiNames;
use crate::pddl::validate::parse_step;
use serde::Serialize;

/// One EAI action.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(untagged)]
pub enum EaiAction {
    VirtualHome {
        name: String,
        args: Vec<(String, u32)>,
    },
    Behavior {
        action: String,
        object: String,
    },
}

impl EaiAction {
    pub fn name(&self) -> &str {
        match self {
            EaiAction::VirtualHome { name, .. } => name,
            EaiAction::Behavior { action, .. } => action,
        }
    }
}

impl std::fmt::Display for EaiAction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EaiAction::VirtualHome { name, args } => {
                write!(f, "[{name}]")?;
                for (c, id) in args {
                    write!(f, " <{c}> ({id})")?;
                }
                Ok(())
            }
            EaiAction::Behavior { action, object } => write!(f, "{action} {object}"),
        }
    }
}

/// A plan step and what it became.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ConvertedStep {
    pub pddl: String,
    pub eai: Option<EaiAction>,
    /// Why the step has no EAI action.
    pub error: Option<String>,
}

fn vh_object(
    names: &std::collections::BTreeMap<String, (String, u32)>,
    arg: &str,
) -> Result<(String, u32), String> {
    if let Some(v) = names.get(arg) {
        return Ok(v.clone());
    }
    // A name the model wrote itself: `<anything>_<id>` with a known id.
    let id = arg.rsplit('_').next().and_then(|s| s.parse::<u32>().ok());
    id.and_then(|id| names.values().find(|(_, i)| *i == id).cloned())
        .ok_or_else(|| {
            format!(
                "`{arg}` is not a relevant object of the instance (objects are named <class>_<id>)"
            )
        })
}

/// Converts one step.
pub fn convert_step(names: &EaiNames, step: &str) -> ConvertedStep {
    let result = (|| {
        let (name, args) = parse_step(step).ok_or("an empty step")?;
        match names {
            EaiNames::VirtualHome(map) => Ok(EaiAction::VirtualHome {
                name: name.to_uppercase(),
                args: args
                    .iter()
                    .map(|a| vh_object(map, a))
                    .collect::<Result<_, _>>()?,
            }),
            EaiNames::Behavior(map) => {
                let args: Vec<&String> = args.iter().filter(|a| !a.starts_with("agent")).collect();
                let targets: Vec<&String> =
                    if (name.contains("place") || name.contains("transfer")) && args.len() > 1 {
                        args[1..].to_vec()
                    } else {
                        args
                    };
                let objects: Vec<String> = targets
                    .iter()
                    .map(|a| {
                        map.get(a.as_str())
                            .cloned()
                            .ok_or_else(|| format!("`{a}` is not an object of the activity"))
                    })
                    .collect::<Result<_, _>>()?;
                if objects.is_empty() {
                    return Err(format!("`{name}` names no object"));
                }
                Ok(EaiAction::Behavior {
                    action: name.to_uppercase(),
                    object: objects.join(","),
                })
            }
        }
    })();
    match result {
        Ok(a) => ConvertedStep {
            pddl: step.to_string(),
            eai: Some(a),
            error: None,
        },
        Err(e) => ConvertedStep {
            pddl: step.to_string(),
            eai: None,
            error: Some(e),
        },
    }
}

/// The `llm_output` text of the actions for the official evaluator of `names`' env.
pub fn output_text(names: &EaiNames, actions: &[EaiAction]) -> String {
    match names {
        EaiNames::VirtualHome(_) => {
            let parts: Vec<String> = actions
                .iter()
                .filter_map(|a| match a {
                    EaiAction::VirtualHome { name, args } if args.is_empty() => {
                        Some(format!("\"{name}\": [ ]"))
                    }
                    EaiAction::VirtualHome { name, args } => {
                        let inner: Vec<String> = args
                            .iter()
                            .map(|(c, id)| {
                                format!("{}, {id}", serde_json::Value::String(c.clone()))
                            })
                            .collect();
                        Some(format!("\"{name}\": [{}]", inner.join(", ")))
                    }
                    EaiAction::Behavior { .. } => None,
                })
                .collect();
            format!("{{{}}}", parts.join(", "))
        }
        EaiNames::Behavior(_) => {
            let list: Vec<serde_json::Value> = actions
                .iter()
                .filter_map(|a| match a {
                    EaiAction::Behavior { action, object } => {
                        Some(serde_json::json!({"action": action, "object": object}))
                    }
                    EaiAction::VirtualHome { .. } => None,
                })
                .collect();
            serde_json::to_string(&list).unwrap_or_else(|_| "[]".into())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[test]
    fn virtualhome_steps_become_the_official_shape() {
        let names = EaiNames::VirtualHome(BTreeMap::from([
            ("soap_1002".to_string(), ("soap".to_string(), 1002)),
            (
                "washing_machine_1001".to_string(),
                ("washing_machine".to_string(), 1001),
            ),
        ]));
        let steps = [
            "(walk washing_machine_1001)",
            "(PUTBACK soap_1002 washer_1001)",
            "(sleep)",
            "(grab cup_7)",
        ];
        let conv: Vec<ConvertedStep> = steps.iter().map(|s| convert_step(&names, s)).collect();
        assert_eq!(
            conv[1].eai.as_ref().unwrap().to_string(),
            "[PUTBACK] <soap> (1002) <washing_machine> (1001)"
        );
        assert!(conv[3].error.as_ref().unwrap().contains("`cup_7`"));
        let actions: Vec<EaiAction> = conv.into_iter().filter_map(|c| c.eai).collect();
        assert_eq!(
            output_text(&names, &actions),
            r#"{"WALK": ["washing_machine", 1001], "PUTBACK": ["soap", 1002, "washing_machine", 1001], "SLEEP": [ ]}"#
        );
    }

    #[test]
    fn behavior_place_actions_name_their_target() {
        let names = EaiNames::Behavior(BTreeMap::from([
            ("apple_n_01_1".to_string(), "apple_0".to_string()),
            (
                "electric_refrigerator_n_01_1".to_string(),
                "fridge_97".to_string(),
            ),
        ]));
        let a = convert_step(
            &names,
            "(right_place_inside apple_n_01_1 electric_refrigerator_n_01_1 agent_n_01_1)",
        );
        assert_eq!(
            a.eai.as_ref().unwrap().to_string(),
            "RIGHT_PLACE_INSIDE fridge_97"
        );
        let b = convert_step(&names, "navigate_to apple_n_01_1 agent_n_01_1");
        assert_eq!(
            output_text(&names, &[a.eai.unwrap(), b.eai.unwrap()]),
            r#"[{"action":"RIGHT_PLACE_INSIDE","object":"fridge_97"},{"action":"NAVIGATE_TO","object":"apple_0"}]"#
        );
    }
}

//! Instance identifiers and their aliases. VirtualHome instances print in the
//! challenge form `scene_1_429_1` and accept the package form `429_1`; BEHAVIOR
//! instances are demo names.

use super::pair::{Env, Task};
use serde::{Serialize, Serializer};
use std::fmt;

/// The identifier of one instance.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum InstanceId {
    /// A VirtualHome script in a scene: `scene_<scene>_<file_id>`.
    VirtualHome { scene: u32, file_id: String },
    /// A BEHAVIOR demo name.
    Behavior(String),
}

impl InstanceId {
    /// Reads an identifier as a user or a file writes it. VirtualHome accepts
    /// `scene_N_<id>` and the bare `<id>` (scene 1).
    pub fn parse(env: Env, text: &str) -> InstanceId {
        let text = text.trim();
        match env {
            Env::Behavior => InstanceId::Behavior(text.to_string()),
            Env::VirtualHome => match split_scene(text) {
                Some((scene, rest)) => InstanceId::VirtualHome {
                    scene,
                    file_id: rest.to_string(),
                },
                None => InstanceId::VirtualHome {
                    scene: 1,
                    file_id: text.to_string(),
                },
            },
        }
    }

    /// A scene-1 VirtualHome identifier from a package file id.
    pub fn vh(file_id: &str) -> InstanceId {
        InstanceId::VirtualHome {
            scene: 1,
            file_id: file_id.to_string(),
        }
    }

    pub fn env(&self) -> Env {
        match self {
            InstanceId::VirtualHome { .. } => Env::VirtualHome,
            InstanceId::Behavior(_) => Env::Behavior,
        }
    }

    /// The challenge form: `scene_1_429_1`, or the demo name.
    pub fn challenge_form(&self) -> String {
        self.to_string()
    }

    /// The form the official evaluator expects in a response file for `task`:
    /// VirtualHome uses the bare id except in subgoal decomposition.
    pub fn package_form(&self, task: Task) -> String {
        match self {
            InstanceId::VirtualHome { file_id, .. } if task != Task::SubgoalDecomposition => {
                file_id.clone()
            }
            other => other.to_string(),
        }
    }
}

/// `scene_12_27_2` → (12, "27_2").
fn split_scene(text: &str) -> Option<(u32, &str)> {
    let rest = text.strip_prefix("scene_")?;
    let (num, tail) = rest.split_once('_')?;
    let scene = num.parse().ok()?;
    (!tail.is_empty()).then_some((scene, tail))
}

impl fmt::Display for InstanceId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InstanceId::VirtualHome { scene, file_id } => write!(f, "scene_{scene}_{file_id}"),
            InstanceId::Behavior(demo) => f.write_str(demo),
        }
    }
}

impl Serialize for InstanceId {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn virtualhome_aliases_name_the_same_instance() {
        let a = InstanceId::parse(Env::VirtualHome, "scene_1_429_1");
        let b = InstanceId::parse(Env::VirtualHome, "429_1");
        assert_eq!(a, b);
        assert_eq!(a.to_string(), "scene_1_429_1");
        assert_eq!(a.package_form(Task::GoalInterpretation), "429_1");
        assert_eq!(a.package_form(Task::SubgoalDecomposition), "scene_1_429_1");
    }

    #[test]
    fn other_scenes_keep_their_number() {
        let id = InstanceId::parse(Env::VirtualHome, "scene_2_27_2");
        assert_eq!(
            id,
            InstanceId::VirtualHome {
                scene: 2,
                file_id: "27_2".into()
            }
        );
        assert_ne!(id, InstanceId::vh("27_2"));
    }

    #[test]
    fn malformed_scene_prefixes_are_taken_literally() {
        for text in ["scene_x_1", "scene_1_", "scene_"] {
            let id = InstanceId::parse(Env::VirtualHome, text);
            assert_eq!(
                id,
                InstanceId::VirtualHome {
                    scene: 1,
                    file_id: text.into()
                }
            );
        }
    }

    #[test]
    fn behavior_ids_are_demo_names() {
        let demo = "bottling_fruit_0_Wainscott_0_int_0_2021-05-24_19-46-46";
        let id = InstanceId::parse(Env::Behavior, demo);
        assert_eq!(id.to_string(), demo);
        assert_eq!(id.package_form(Task::SubgoalDecomposition), demo);
    }
}

//! A leaderboard submission from one session per pair and the
//! evaluation-phase prompt files: the outputs in the leaderboard's form
//! (challenge identifiers `scene_N_…` for VirtualHome, demo names for
//! BEHAVIOR) or in the package form the local official evaluator reads (the
//! dev instances only); the check before anything is written (every
//! identifier of the prompt file answered exactly once, no empty output,
//! counts per scene); and the zip the leaderboard takes (the 8 outputs files
//! at its root, as the starter kit's `sample_submission/`).

use super::store::Session;
use crate::data::prompt_file::PromptFile;
use crate::data::{InstanceId, InstanceSet, Pair};
use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::Path;

/// Which identifiers an outputs file carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// Challenge identifiers for VirtualHome, demo names for BEHAVIOR; every instance.
    Leaderboard,
    /// The package form (`27_2`, `scene_1_27_2` in subgoal decomposition);
    /// only the instances the package knows.
    Package,
}

/// One pair's outputs, ready to write, and what the check found.
#[derive(Debug, Clone)]
pub struct PairSubmission {
    pub pair: Pair,
    /// `(identifier, llm_output)` in prompt-file order.
    pub entries: Vec<(String, String)>,
    pub check: Check,
}

/// What the check before writing found for one pair.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Check {
    /// Identifiers in the prompt file.
    pub expected: usize,
    /// Of them, those with a non-empty output.
    pub answered: usize,
    /// Identifiers without a reply, each with why (the latest record's error).
    pub missing: Vec<(String, String)>,
    /// Identifiers whose output is empty (or only white space).
    pub empty: Vec<String>,
    /// Identifiers that would be written more than once.
    pub duplicates: Vec<String>,
    /// VirtualHome: per scene, (in the prompt file, answered).
    pub scenes: BTreeMap<u32, (usize, usize)>,
    /// Answered instances that have no ground truth (not in the dev set).
    pub no_ground_truth: usize,
    /// Answered instances left out of a package-form file (not in the dev set).
    pub left_out: usize,
    /// Instances the session answered that the prompt file does not name (not written).
    pub extra: usize,
}

impl Check {
    /// Nothing missing, empty or duplicated.
    pub fn ok(&self) -> bool {
        self.missing.is_empty() && self.empty.is_empty() && self.duplicates.is_empty()
    }

    /// The report: a headline, then one line per kind of problem.
    pub fn lines(&self, pair: Pair) -> Vec<String> {
        let scenes = if self.scenes.is_empty() {
            String::new()
        } else {
            let parts: Vec<String> = self
                .scenes
                .iter()
                .map(|(s, (n, a))| format!("scene {s} {a}/{n}"))
                .collect();
            format!(" ({})", parts.join(", "))
        };
        let mut out = vec![format!(
            "{pair}: {} of {} answered{scenes}{}{}{}",
            self.answered,
            self.expected,
            if self.no_ground_truth > 0 {
                format!("; {} without ground truth", self.no_ground_truth)
            } else {
                String::new()
            },
            if self.left_out > 0 {
                format!("; {} left out of the package form", self.left_out)
            } else {
                String::new()
            },
            if self.extra > 0 {
                format!(
                    "; {} answered but not in the prompt file (not written)",
                    self.extra
                )
            } else {
                String::new()
            },
        )];
        let shown = |ids: &mut dyn Iterator<Item = String>| -> String {
            let ids: Vec<String> = ids.collect();
            let more = ids.len().saturating_sub(5);
            let mut s = ids.into_iter().take(5).collect::<Vec<_>>().join(", ");
            if more > 0 {
                s.push_str(&format!(", … {more} more"));
            }
            s
        };
        if !self.missing.is_empty() {
            out.push(format!(
                "  missing {}: {}",
                self.missing.len(),
                shown(&mut self.missing.iter().map(|(id, why)| format!("{id} ({why})")))
            ));
        }
        if !self.empty.is_empty() {
            out.push(format!(
                "  empty output {}: {}",
                self.empty.len(),
                shown(&mut self.empty.iter().cloned())
            ));
        }
        if !self.duplicates.is_empty() {
            out.push(format!(
                "  written more than once {}: {}",
                self.duplicates.len(),
                shown(&mut self.duplicates.iter().cloned())
            ));
        }
        out
    }
}

/// `pair`'s outputs in `form` from `session`'s latest reply per instance,
/// for every entry of `file`, checked; `known` is the package's dev set.
pub fn build(
    pair: Pair,
    file: &PromptFile,
    session: &Session,
    known: &InstanceSet,
    form: Form,
) -> PairSubmission {
    let latest: HashMap<&str, &super::SessionRecord> = session
        .latest()
        .into_iter()
        .map(|r| (r.identifier.as_str(), r))
        .collect();
    let mut check = Check::default();
    let mut entries = Vec::new();
    let mut named = std::collections::HashSet::new();
    for entry in &file.entries {
        let id = entry.id(pair);
        let challenge = id.to_string();
        named.insert(challenge.clone());
        check.expected += 1;
        let scene = match &id {
            InstanceId::VirtualHome { scene, .. } => Some(*scene),
            InstanceId::Behavior(_) => None,
        };
        if let Some(s) = scene {
            check.scenes.entry(s).or_default().0 += 1;
        }
        let record = latest.get(challenge.as_str());
        let Some(text) = record.and_then(|r| r.scored_output()) else {
            let why = record
                .and_then(|r| r.error.clone())
                .unwrap_or_else(|| "no reply yet".to_string());
            check.missing.push((challenge, why));
            continue;
        };
        if text.trim().is_empty() {
            check.empty.push(challenge);
            continue;
        }
        check.answered += 1;
        if let Some(s) = scene {
            check.scenes.entry(s).or_default().1 += 1;
        }
        let in_dev_set = known.get(&entry.identifier).is_some();
        if !in_dev_set {
            check.no_ground_truth += 1;
        }
        let identifier = match form {
            Form::Leaderboard => challenge,
            Form::Package if in_dev_set => id.package_form(pair.task),
            Form::Package => {
                check.left_out += 1;
                continue;
            }
        };
        entries.push((identifier, text.to_string()));
    }
    check.extra = latest
        .keys()
        .filter(|id| !named.contains(**id))
        .filter(|id| latest[**id].scored_output().is_some())
        .count();
    let mut count: HashMap<&str, usize> = HashMap::new();
    for (id, _) in &entries {
        *count.entry(id.as_str()).or_default() += 1;
    }
    check.duplicates = entries
        .iter()
        .filter(|(id, _)| count[id.as_str()] > 1)
        .map(|(id, _)| id.clone())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    PairSubmission {
        pair,
        entries,
        check,
    }
}

impl PairSubmission {
    /// The outputs file's name: `<env>_<task>_outputs.json`.
    pub fn file_name(&self) -> String {
        format!("{}_outputs.json", self.pair.file_stem())
    }

    /// The outputs file `[{"identifier", "llm_output"}]`.
    pub fn json(&self) -> String {
        let list: Vec<serde_json::Value> = self
            .entries
            .iter()
            .map(|(id, text)| serde_json::json!({"identifier": id, "llm_output": text}))
            .collect();
        serde_json::to_string_pretty(&list).expect("outputs serialize") + "\n"
    }
}

/// Writes `files` (name, contents) into a zip at `path`, at its root, atomically.
pub fn write_zip(path: &Path, files: &[(String, String)]) -> std::io::Result<()> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, text) in files {
        zip.start_file(name.as_str(), options)
            .map_err(std::io::Error::other)?;
        zip.write_all(text.as_bytes())?;
    }
    let bytes = zip.finish().map_err(std::io::Error::other)?.into_inner();
    crate::atomic::write(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_zip_holds_the_files_at_its_root() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.zip");
        let files = vec![
            ("a_outputs.json".to_string(), "[]\n".to_string()),
            ("b_outputs.json".to_string(), "[1]\n".to_string()),
        ];
        write_zip(&path, &files).unwrap();
        let mut z = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
        assert_eq!(z.len(), 2);
        let mut text = String::new();
        std::io::Read::read_to_string(&mut z.by_name("b_outputs.json").unwrap(), &mut text)
            .unwrap();
        assert_eq!(text, "[1]\n");
    }
}

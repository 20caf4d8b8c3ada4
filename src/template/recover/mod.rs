//! Templates over any instance: the organizers' variables read back out of an
//! organizers' prompt, so our templates render for instances that exist only
//! as a prompt (the challenge's evaluation-phase files: VirtualHome scenes 2–7
//! have no ground truth and no scene data).
//!
//! A prompt *version* is a [`Frame`] learned, never pasted: the `package`
//! version from the package's prompts (VirtualHome goal interpretation: the
//! organizers' template read from the package, filled by us), another version
//! from any prompts file (the challenge starter kit's) through
//! [`Recoverer::learn`]. Both learn from the prompts whose instances the
//! package knows, with our variables as the known values; the variable order
//! is the organizers' template's. [`derive`] turns the organizers' values into
//! the [`Vars`] our templates get, marking what a prompt cannot give.
//!
//! [`variables`] answers from a process-wide registry: the package version of
//! each pair is learned on first use from the data cache; [`learn_prompts`]
//! adds the version of a prompts file.

mod derive;
pub mod frame;
pub mod order;

pub use frame::Frame;

use crate::data::{EaiData, InstanceSet, Pair};
use crate::template::dialect::Segment;
use crate::template::official::organizers_template;
use crate::template::vars::{Variables, Vars};
use frame::{ParseFailure, Sample};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// Why a prompt's variables cannot be recovered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RecoverError {
    #[error("{pair} {identifier}: {part} does not read: {why} (prompt versions tried: {versions})")]
    Unparseable {
        pair: Pair,
        identifier: String,
        /// The variable or fixed text that failed.
        part: String,
        why: String,
        versions: String,
    },
    #[error("{pair}: cannot learn the prompt version `{version}`: {why}")]
    Learn {
        pair: Pair,
        version: String,
        why: String,
    },
    #[error("{0}")]
    Data(String),
}

impl RecoverError {
    /// The part that failed, for an unparseable prompt.
    pub fn part(&self) -> Option<&str> {
        match self {
            RecoverError::Unparseable { part, .. } => Some(part),
            _ => None,
        }
    }
}

fn data_error(e: impl std::fmt::Display) -> RecoverError {
    RecoverError::Data(e.to_string())
}

/// The organizers' values of one prompt, in the text order of its version.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recovered {
    pub version: String,
    /// (variable, text as the prompt shows it); a name repeats where the text repeats it.
    pub values: Vec<(String, String)>,
}

/// The prompt versions of one pair and the derivations of its variables.
pub struct Recoverer {
    pair: Pair,
    layout: Vec<Segment>,
    frames: Vec<Frame>,
    shared: Arc<derive::Shared>,
    set: Arc<InstanceSet>,
    /// Our values of the layout's variables per dev instance (the learning
    /// teacher), each with the alternatives of [`ALSO_SHOWN_AS`].
    known: Arc<HashMap<String, Vec<Vec<String>>>>,
}

impl Clone for Recoverer {
    fn clone(&self) -> Self {
        Recoverer {
            pair: self.pair,
            layout: self.layout.clone(),
            frames: self.frames.clone(),
            shared: Arc::clone(&self.shared),
            set: Arc::clone(&self.set),
            known: Arc::clone(&self.known),
        }
    }
}

/// An organizers' variable and our variable holding the text another data
/// version shows in its place (the starter kit's BEHAVIOR transition-modeling
/// prompts show the problem with its `same_obj` facts).
const ALSO_SHOWN_AS: &[(&str, &str)] = &[("problem_file", "problem_file_full")];

/// The name of the version learned from the package.
pub const PACKAGE: &str = "package";

impl Recoverer {
    /// The pair's recoverer with its `package` version learned.
    pub fn new(data: &EaiData, pair: Pair) -> Result<Self, RecoverError> {
        let organizers = organizers_template(data, pair)
            .map_err(data_error)?
            .ok_or_else(|| data_error(format!("{pair}: no organizers' template")))?;
        let layout = organizers.segments();
        let set = data.pair(pair).map_err(data_error)?;
        let vars = Variables::new(data, pair).map_err(data_error)?;
        let names: Vec<String> = layout
            .iter()
            .filter_map(Segment::var)
            .map(str::to_string)
            .collect();
        let mut known = HashMap::new();
        let mut package = Vec::new();
        for inst in set.iter() {
            let v = vars.compute(inst).map_err(data_error)?;
            let values: Vec<Vec<String>> = names
                .iter()
                .map(|n| {
                    let also = ALSO_SHOWN_AS
                        .iter()
                        .filter(|(a, _)| a == n)
                        .map(|(_, b)| *b);
                    std::iter::once(n.as_str())
                        .chain(also)
                        .filter_map(|m| v.get(m).map(str::to_string))
                        .collect()
                })
                .collect();
            let prompt = match &inst.official_prompt {
                Some(p) => crate::template::Prompt {
                    system: p.system.clone(),
                    user: p.user.clone(),
                }
                .joined(),
                None => organizers
                    .render(&inst.id.to_string(), &v)
                    .map_err(data_error)?,
            };
            package.push(prompt);
            known.insert(inst.id.to_string(), values);
        }
        let mut r = Recoverer {
            pair,
            layout,
            frames: Vec::new(),
            shared: Arc::new(derive::Shared::load(data, pair).map_err(data_error)?),
            set,
            known: Arc::new(known),
        };
        let corpus: Vec<(String, String)> = r
            .set
            .iter()
            .map(|i| i.id.to_string())
            .zip(package)
            .collect();
        r.learn(PACKAGE, &corpus)?;
        Ok(r)
    }

    pub fn pair(&self) -> Pair {
        self.pair
    }

    /// The versions known, in the order [`recover`](Self::recover) tries them.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Learns the version `version` from a prompts file's `(identifier, prompt)`
    /// entries (those the package knows are the teachers) and adds it; a
    /// version of that name is replaced.
    pub fn learn(
        &mut self,
        version: &str,
        prompts: &[(String, String)],
    ) -> Result<&Frame, RecoverError> {
        let samples: Vec<Sample> = prompts
            .iter()
            .map(|(id, prompt)| Sample {
                prompt,
                values: self
                    .set
                    .get(id)
                    .and_then(|i| self.known.get(&i.id.to_string()))
                    .cloned(),
            })
            .collect();
        let frame =
            Frame::learn(version, &self.layout, &samples).map_err(|e| RecoverError::Learn {
                pair: self.pair,
                version: version.to_string(),
                why: e.0,
            })?;
        self.frames.retain(|f| f.version != version);
        self.frames.push(frame);
        Ok(self.frames.last().expect("just pushed"))
    }

    /// The organizers' values of `prompt` (named `identifier` in errors), read
    /// with the first version that reads it whole.
    pub fn recover(&self, identifier: &str, prompt: &str) -> Result<Recovered, RecoverError> {
        let mut closest: Option<ParseFailure> = None;
        for f in &self.frames {
            match f.parse(prompt) {
                Ok(values) => {
                    return Ok(Recovered {
                        version: f.version.clone(),
                        values: f.variables().iter().cloned().zip(values).collect(),
                    });
                }
                Err(e) => {
                    if closest.as_ref().is_none_or(|c| c.depth < e.depth) {
                        closest = Some(e);
                    }
                }
            }
        }
        let failure = closest.unwrap_or_else(|| ParseFailure {
            part: "the prompt".into(),
            why: "no prompt version is known".into(),
            depth: 0,
        });
        Err(RecoverError::Unparseable {
            pair: self.pair,
            identifier: identifier.to_string(),
            part: failure.part,
            why: failure.why,
            versions: self
                .frames
                .iter()
                .map(|f| f.version.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })
    }

    /// `rec` written in its own version.
    pub fn render(&self, rec: &Recovered) -> Result<String, RecoverError> {
        let frame = self
            .frames
            .iter()
            .find(|f| f.version == rec.version)
            .ok_or_else(|| {
                data_error(format!(
                    "{}: unknown prompt version `{}`",
                    self.pair, rec.version
                ))
            })?;
        let values: Vec<String> = rec.values.iter().map(|(_, v)| v.clone()).collect();
        Ok(frame.render(&values))
    }

    /// The [`Vars`] of `rec`: the organizers' values, our derived ones, and
    /// the ones a prompt cannot give marked unavailable.
    pub fn vars(&self, identifier: &str, rec: &Recovered) -> Result<Vars, RecoverError> {
        self.shared
            .derive(&rec.values)
            .map_err(|(part, why)| RecoverError::Unparseable {
                pair: self.pair,
                identifier: identifier.to_string(),
                part: format!("`{part}`"),
                why,
                versions: rec.version.clone(),
            })
    }

    /// [`recover`](Self::recover) then [`vars`](Self::vars).
    pub fn variables(&self, identifier: &str, prompt: &str) -> Result<Vars, RecoverError> {
        let rec = self.recover(identifier, prompt)?;
        self.vars(identifier, &rec)
    }
}

fn registry() -> &'static Mutex<HashMap<Pair, Recoverer>> {
    static REGISTRY: OnceLock<Mutex<HashMap<Pair, Recoverer>>> = OnceLock::new();
    REGISTRY.get_or_init(|| Mutex::new(HashMap::new()))
}

/// Runs `f` on the registry's recoverer of `pair`, built on first use from
/// the data cache (the registry stays locked meanwhile: no copy per prompt).
fn with_registered<T>(
    pair: Pair,
    f: impl FnOnce(&mut Recoverer) -> Result<T, RecoverError>,
) -> Result<T, RecoverError> {
    let mut map = registry().lock().unwrap_or_else(|e| e.into_inner());
    let recoverer = match map.entry(pair) {
        std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
        std::collections::hash_map::Entry::Vacant(e) => {
            let data = EaiData::fetch_and_open().map_err(data_error)?;
            e.insert(Recoverer::new(&data, pair)?)
        }
    };
    f(recoverer)
}

/// Adds the version `version` of `pair`, learned from a prompts file's
/// `(identifier, prompt)` entries, to the registry [`variables`] reads.
pub fn learn_prompts(
    pair: Pair,
    version: &str,
    prompts: &[(String, String)],
) -> Result<(), RecoverError> {
    with_registered(pair, |r| r.learn(version, prompts).map(drop))
}

/// The variables our templates get, from an organizers' prompt of `pair`
/// (any version the registry knows: the package's, and those added by
/// [`learn_prompts`]).
pub fn variables(pair: Pair, identifier: &str, prompt: &str) -> Result<Vars, RecoverError> {
    with_registered(pair, |r| r.variables(identifier, prompt))
}

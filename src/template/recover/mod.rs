//! Recovering the organizers' variables from an organizers' prompt, so that
//! our templates render for instances that exist only as a prompt (the
//! evaluation phase's scenes 2–7). The run plan calls [`variables`] once per
//! such instance; an error becomes that instance's render failure.

use super::Vars;
use crate::data::Pair;

/// A prompt whose variables could not be recovered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{identifier}: {part}: {reason}")]
pub struct RecoverError {
    /// The instance, as the prompt file names it.
    pub identifier: String,
    /// The part of the prompt that failed.
    pub part: String,
    pub reason: String,
}

/// The variables of `pair`'s templates for the instance `identifier`, read
/// back from its organizers' `prompt`.
pub fn variables(pair: Pair, identifier: &str, _prompt: &str) -> Result<Vars, RecoverError> {
    Err(RecoverError {
        identifier: identifier.to_string(),
        part: "the whole prompt".to_string(),
        reason: format!("prompt recovery for {pair} is not implemented yet"),
    })
}

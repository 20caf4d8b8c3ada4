//! Errors that stop a run before it starts (the instance set, the template);
//! failures of single instances are records, not errors.

use crate::data::DataError;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Data(#[from] DataError),
    #[error("{message}")]
    Template { message: String },
}

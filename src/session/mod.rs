//! The session store: every run of a template through a provider (and every
//! imported outputs file) saved as one directory of human-readable files —
//! `meta.json` (written atomically), `records.jsonl` (one line per finished
//! instance, appended as it arrives) — plus the store-wide annotation flags,
//! comparisons with a paired significance test, the ablation table and the
//! batch config that `export` writes.

pub mod ablation;
pub mod compare;
pub mod error;
pub mod export;
pub mod flags;
pub mod import;
pub mod lock;
pub mod meta;
pub mod record;
pub mod stats;
pub mod store;
pub mod submission;
pub mod summary;

pub use error::SessionError;
pub use flags::{Flag, Flags};
pub use meta::{ProviderInfo, SessionMeta, SessionStatus, Source, Summary, TemplateInfo};
pub use record::SessionRecord;
pub use store::{SESSIONS_ENV, Session, SessionWriter, Store};

//! `eaiw export SESSION --out run.toml`: the session's template (pinned by
//! hash, with a copy of the file), provider, parameters, post-processing and
//! instance set as a batch config.

use super::{ExportArgs, Failure};
use std::io::Write;

pub fn run(args: &ExportArgs, out: &mut impl Write) -> Result<(), Failure> {
    let store = args.store.store();
    let session = store.load(&args.session)?;
    let batch_out = args
        .batch_out
        .clone()
        .unwrap_or_else(|| format!("runs/{}", args.session));
    let written = crate::session::export::export(&session.meta, &args.out, &batch_out)?;
    for p in written {
        writeln!(out, "wrote {}", p.display())?;
    }
    writeln!(
        out,
        "run it with: eaiw batch --config {}",
        args.out.display()
    )?;
    Ok(())
}

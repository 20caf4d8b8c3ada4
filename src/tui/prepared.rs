//! Per-instance template variables of one pair, computed once (for
//! VirtualHome each instance's scene graph is read and described), so that
//! re-rendering every prompt after a template save is only string work.

use crate::data::{EaiData, Pair};
use crate::template::Vars;

/// The variables of every instance of `pair`, in the pair's instance order.
#[derive(Debug)]
pub struct VarsTable {
    pub pair: Pair,
    /// Per instance, its variables or why they could not be computed.
    pub vars: Vec<Result<Vars, String>>,
}

impl VarsTable {
    /// Computes the table (seconds for VirtualHome in a debug build: run it
    /// off the event loop).
    pub fn compute(data: &EaiData, pair: Pair) -> Result<VarsTable, String> {
        let set = data.pair(pair).map_err(|e| e.to_string())?;
        let variables = crate::run::vars::variables(data, pair).map_err(|e| e.to_string())?;
        let vars = set
            .iter()
            .map(|inst| variables.compute(inst).map_err(|e| e.to_string()))
            .collect();
        Ok(VarsTable { pair, vars })
    }
}

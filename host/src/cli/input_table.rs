//! The input table of `physrc simulate`: CSV with a first column `time`,
//! then one column per input (`name` or `name[i]`); each row's values hold
//! from its time until the next row's (zero-order hold). Read as a
//! [`NumberTable`] (quoted headers and a UTF-8 byte-order mark are fine).
//! Times must increase strictly: a repeated time would hide a row.

use super::number_table::NumberTable;
use crate::plugin::{ComponentDesc, Instance};
use anyhow::{anyhow, bail, Context};
use physrc_abi::{Causality, VarType};
use std::path::Path;

/// A zero-order-hold input table.
pub struct InputTable {
    /// (value_ref, element, length) per column.
    targets: Vec<(u32, usize, usize)>,
    times: Vec<f64>,
    rows: Vec<Vec<f64>>,
}

impl InputTable {
    pub fn read(path: &Path, desc: &ComponentDesc) -> anyhow::Result<InputTable> {
        let bytes = crate::files::read_regular(path, crate::files::MAX_DATA_BYTES)
            .with_context(|| format!("cannot read {}", path.display()))?;
        InputTable::parse(path, &bytes, desc)
    }

    /// Parse `bytes`, the contents of `path` (named in errors).
    pub fn parse(path: &Path, bytes: &[u8], desc: &ComponentDesc) -> anyhow::Result<InputTable> {
        let table = NumberTable::parse(path, bytes)?;
        let at = |line: u64| format!("{}:{line}", path.display());
        let hline = table.header_line;
        if table.header.first().map(String::as_str) != Some("time") {
            bail!(
                "{}: the first column must be 'time', got '{}'",
                at(hline),
                table.header[0]
            );
        }
        let mut targets = Vec::new();
        for (col, name) in table.header.iter().enumerate().skip(1) {
            let (var, element) = desc
                .address(name)
                .map_err(|e| anyhow!("{} column {}: {e}", at(hline), col + 1))?;
            if var.causality != Causality::Input || var.var_type != VarType::F64 {
                bail!(
                    "{} column {}: '{}' is not an f64 input",
                    at(hline),
                    col + 1,
                    var.name
                );
            }
            if element.is_none() && var.length > 1 {
                bail!(
                    "{} column {}: '{}' is an array; name one element as {}[i]",
                    at(hline),
                    col + 1,
                    var.name,
                    var.name
                );
            }
            targets.push((var.value_ref, element.unwrap_or(0), var.length));
        }
        let (mut times, mut rows) = (Vec::new(), Vec::<Vec<f64>>::new());
        for (line, values) in table.rows {
            if let Some(col) = values.iter().position(|v| !v.is_finite()) {
                bail!("{} column {}: value must be finite", at(line), col + 1);
            }
            if let Some(&last) = times.last() {
                if values[0] <= last {
                    bail!(
                        "{}: time {} does not come after the previous row's {last}; \
                         times must increase from row to row",
                        at(line),
                        values[0]
                    );
                }
            }
            times.push(values[0]);
            rows.push(values[1..].to_vec());
        }
        if times.is_empty() {
            bail!("{}: the table has a header but no rows", path.display());
        }
        Ok(InputTable {
            targets,
            times,
            rows,
        })
    }

    /// The time from which a column sets element `element` (None: any
    /// element) of the variable at `value_ref`, if one does.
    pub fn sets_from(&self, value_ref: u32, element: Option<usize>) -> Option<f64> {
        self.targets
            .iter()
            .any(|&(vr, e, _)| vr == value_ref && element.is_none_or(|x| x == e))
            .then(|| self.times[0])
    }

    /// Set the inputs held at time `t`: the last row whose time is <= t.
    /// Before the first row nothing is set (start values hold).
    pub fn apply(&self, inst: &mut Instance, t: f64) -> anyhow::Result<()> {
        // Tolerate the rounding of t = k·h against tabulated times.
        let tol = 1e-9 * t.abs().max(1.0);
        let n = self.times.partition_point(|&x| x <= t + tol);
        if n == 0 {
            return Ok(());
        }
        let row = &self.rows[n - 1];
        for (&(vr, element, len), &value) in self.targets.iter().zip(row) {
            if len == 1 {
                inst.set_f64(&[vr], &[value])?;
            } else {
                let mut all = vec![0.0; len];
                inst.get_f64(&[vr], &mut all)?;
                all[element] = value;
                inst.set_f64(&[vr], &all)?;
            }
        }
        Ok(())
    }
}

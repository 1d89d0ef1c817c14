//! Summaries, figures and the Markdown report of a run, rebuilt from the
//! trial log alone.

use std::path::Path;

/// Write everything derived from `dir/trials.jsonl`.
pub fn write_all(_dir: &Path, _verbose: bool) -> anyhow::Result<()> {
    Ok(())
}

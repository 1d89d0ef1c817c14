//! `physrc report DIR`: rebuild a run's summary, figures and report from its
//! trial log (e.g. after a partial run, or with a newer physrc).

use super::CliResult;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
#[command(after_help = "\
Robustness table: with a findings profile (`[report] findings`), report.md
has a table of each finding's verdict across variants: the slices of this
run's grid besides A and tau, and every --variant run. Variants differ in
numerics/statistics settings (`seed`, `model.parameters.tolerance`,
`readout.lambda`) or in modelling choices (any other setting, e.g.
`readout.nodes`, sensor noise, the NARMA input range); the class follows
from the scenario copies, which are compared key by key. A verdict is firm
only if it is the same under every numerics variant of one modelling
choice. Example, a converged reference beside the default run:

  physrc report runs/paper --variant converged=runs/paper-converged

The table is rebuilt only by the command that names the variants; a later
`physrc report DIR` without them leaves it out.")]
pub struct Args {
    /// A run's output folder (holds trials.jsonl).
    dir: PathBuf,
    /// Another run's output folder to compare the findings with, as
    /// LABEL=DIR (repeatable): a row of the robustness table, labelled.
    #[arg(long = "variant", value_name = "LABEL=DIR", value_parser = parse_variant)]
    variants: Vec<(String, PathBuf)>,
}

fn parse_variant(s: &str) -> Result<(String, PathBuf), String> {
    match s.split_once('=') {
        Some((label, dir)) if !label.trim().is_empty() && !dir.is_empty() => {
            Ok((label.trim().to_string(), PathBuf::from(dir)))
        }
        _ => Err(format!(
            "'{s}' is not LABEL=DIR (a label, '=', a run's output folder)"
        )),
    }
}

pub fn run(args: Args) -> CliResult {
    let _lock = crate::run::lock::FolderLock::acquire(&args.dir, "report")?;
    let w = crate::report::write_with(&args.dir, false, &args.variants)?;
    println!(
        "{} trial(s) ok, {} failed; report: {}; summary: {}; {} figure(s) in {}",
        w.ok,
        w.failed,
        w.report.display(),
        w.summary.display(),
        w.figures.len(),
        args.dir.join(crate::report::figures::FOLDER).display()
    );
    Ok(ExitCode::SUCCESS)
}

//! `physrc analyse`: a recording made outside physrc, analysed as `physrc
//! run` analyses a simulation. The arguments become the `[data]` section
//! of a scenario (the tasks file's, or NARMA and Legendre by default), so
//! the two ways give the same results and the same output folder (docs/recordings.md).

use super::CliResult;
use crate::recorded::Table;
use crate::run::RunOptions;
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// Recordings: CSV with a header row, .npy or .npz; each is one trial.
    #[arg(required = true)]
    data: Vec<PathBuf>,
    /// The input column (or 1-D array) u_k.
    #[arg(long)]
    input: String,
    /// Node columns: names, 2-D array names, or patterns with * and ?.
    #[arg(long, required = true, num_args = 1..)]
    nodes: Vec<String>,
    /// A time column, checked to increase.
    #[arg(long)]
    time: Option<String>,
    /// Node rows per input sample (the input held over them).
    #[arg(long, default_value_t = 1)]
    samples_per_step: u32,
    /// Steps discarded before training (default: the tasks file's, else a
    /// tenth of the first recording).
    #[arg(long)]
    washout: Option<usize>,
    /// Training steps (default: the tasks file's, else half the rest).
    #[arg(long)]
    train: Option<usize>,
    /// Evaluation steps (default: the tasks file's, else the rest).
    #[arg(long)]
    eval: Option<usize>,
    /// Ridge λ: a number, or "auto" (default: the tasks file's, else auto).
    #[arg(long)]
    lambda: Option<String>,
    /// A scenario file with the tasks, readout, phases and [capacity] to
    /// use (no [model], [input] or [drive]); default: NARMA and Legendre.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Output folder (default: runs/<name>).
    #[arg(long)]
    output: Option<PathBuf>,
    /// Save each trial's readout to readouts/ (as `[dump] readouts = true`).
    #[arg(long)]
    save_readouts: bool,
    /// Use an output folder that holds other results (they are moved aside).
    #[arg(long)]
    force: bool,
    /// Trials analysed at once (default: all cores).
    #[arg(long, short = 'j')]
    jobs: Option<usize>,
    /// No progress output.
    #[arg(long, short = 'q')]
    quiet: bool,
}

/// The tasks of `physrc analyse` without `--scenario`.
const DEFAULT_TASKS: &str = r#"seed = 1

[[task]]
plugin = "narma"

[[task]]
plugin = "legendre"
capacity = { degrees = 10, delays = 51 }
"#;

fn absolute(path: &Path) -> anyhow::Result<PathBuf> {
    Ok(if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()?.join(path)
    })
}

/// The scenario these arguments describe: the tasks file (or the default
/// tasks) with `[data]` and any phases and λ given on the command line.
pub fn scenario_of(args: &Args) -> anyhow::Result<Scenario> {
    let (path, text) = match &args.scenario {
        Some(path) => (
            path.clone(),
            std::fs::read_to_string(path)
                .map_err(|e| anyhow::anyhow!("{}: cannot read the file: {e}", path.display()))?,
        ),
        None => {
            let stem = args.data[0]
                .file_stem()
                .map_or("recording".into(), |s| s.to_string_lossy().into_owned());
            (
                PathBuf::from(format!("{stem}.toml")),
                DEFAULT_TASKS.to_string(),
            )
        }
    };
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e| anyhow::anyhow!("{}: invalid TOML: {e}", path.display()))?;
    if doc.contains_key("data") {
        anyhow::bail!(
            "{}: has a [data] section; `physrc analyse` writes its own from the command line \
             (run that scenario with `physrc run` instead)",
            path.display()
        );
    }
    if !doc.contains_key("seed") {
        // Recorded trials draw nothing at random; the key only names the run.
        doc["seed"] = toml_edit::value(1);
    }
    let mut data = toml_edit::Table::new();
    let files: toml_edit::Array = args
        .data
        .iter()
        .map(|f| absolute(f).map(|p| p.to_string_lossy().into_owned()))
        .collect::<anyhow::Result<Vec<String>>>()?
        .into_iter()
        .collect();
    data["file"] = toml_edit::value(files);
    data["input"] = toml_edit::value(args.input.clone());
    data["nodes"] = toml_edit::value(args.nodes.iter().cloned().collect::<toml_edit::Array>());
    if let Some(time) = &args.time {
        data["time"] = toml_edit::value(time.clone());
    }
    data["samples_per_step"] = toml_edit::value(args.samples_per_step as i64);
    doc["data"] = toml_edit::Item::Table(data);

    let given = [args.washout, args.train, args.eval];
    if given.iter().any(Option::is_some) || !doc.contains_key("phases") {
        let (w, t, e) = default_phases(args, &doc)?;
        let mut phases = toml_edit::Table::new();
        phases["washout"] = toml_edit::value(args.washout.unwrap_or(w) as i64);
        phases["train"] = toml_edit::value(args.train.unwrap_or(t) as i64);
        phases["eval"] = toml_edit::value(args.eval.unwrap_or(e) as i64);
        doc["phases"] = toml_edit::Item::Table(phases);
    }
    if let Some(lambda) = &args.lambda {
        let value = match lambda.as_str() {
            "auto" => toml_edit::value("auto"),
            x => toml_edit::value(
                x.parse::<f64>()
                    .map_err(|_| anyhow::anyhow!("--lambda: '{x}' is not a number or \"auto\""))?,
            ),
        };
        if !doc.contains_key("readout") {
            doc["readout"] = toml_edit::Item::Table(toml_edit::Table::new());
        }
        doc["readout"]["lambda"] = value;
    }
    if args.save_readouts {
        if !doc.contains_key("dump") {
            doc["dump"] = toml_edit::Item::Table(toml_edit::Table::new());
        }
        doc["dump"]["readouts"] = toml_edit::value(true);
    }
    Ok(Scenario::parse(&path, &doc.to_string())?)
}

/// Phases from the tasks file, or a split of the first recording: a tenth
/// washout, then half of the rest to train and the rest to evaluate.
fn default_phases(
    args: &Args,
    doc: &toml_edit::DocumentMut,
) -> anyhow::Result<(usize, usize, usize)> {
    let from_file = |key: &str| {
        doc.get("phases")
            .and_then(|p| p.get(key))
            .and_then(|v| v.as_integer())
            .map(|v| v.max(0) as usize)
    };
    if let (Some(w), Some(t), Some(e)) =
        (from_file("washout"), from_file("train"), from_file("eval"))
    {
        return Ok((w, t, e));
    }
    let table = Table::load(&args.data[0])?;
    let rows = table.numbers(&args.input, "the input")?.values.len();
    let steps = rows / args.samples_per_step.max(1) as usize;
    let washout = args.washout.unwrap_or(steps / 10);
    let rest = steps.saturating_sub(washout);
    let train = args.train.unwrap_or(rest / 2);
    let eval = args.eval.unwrap_or(rest.saturating_sub(train));
    Ok((washout, train, eval))
}

pub fn run(args: Args) -> CliResult {
    if args.jobs == Some(0) {
        anyhow::bail!("--jobs must be at least 1, got 0");
    }
    let scenario = scenario_of(&args)?;
    let options = RunOptions {
        output: args.output.clone(),
        jobs: args
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        shard: None,
        force: args.force,
        isolate: false,
        trial_timeout: None,
        quiet: args.quiet,
    };
    let summary = crate::run::run(&scenario, &options)?;
    super::run::conclude(summary, args.quiet, false)
}

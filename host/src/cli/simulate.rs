//! `physrc simulate`: drive one component with parameters and constant or
//! tabulated (zero-order-hold) inputs and write its outputs over time as CSV.

use super::input_table::InputTable;
use super::CliResult;
use crate::plugin::setting::{split_structural, Scalar, Setting, Split};
use crate::plugin::{ComponentDesc, Instance, SearchPath, VarDesc};
use anyhow::{anyhow, bail, Context};
use physrc_abi::{Causality, VarType};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Plugin id (e.g. `delay-line`), path to a plugin library, or an FMU (`*.fmu`).
    plugin: String,
    /// Set a parameter or a constant input: NAME=VALUE, NAME[i]=VALUE (0-based).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    sets: Vec<String>,
    /// Input table (CSV): first column `time`, then one column per input
    /// (`name` or `name[i]`); each row's values hold until the next row's time.
    #[arg(long, value_name = "FILE.csv")]
    input: Option<PathBuf>,
    /// Simulated time to stop at (s): a whole number of steps, at most
    /// 10 000 000 of them.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    stop_time: f64,
    /// Communication step (s).
    #[arg(long, value_name = "H", allow_negative_numbers = true)]
    step: f64,
    /// Output columns to write (comma-separated `name`, `name[i]` or `name[a..b]`); default: every output.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    outputs: Vec<String>,
    /// Write the CSV here instead of stdout.
    #[arg(long, value_name = "FILE.csv")]
    output: Option<PathBuf>,
}

/// One column of the output table.
struct Column {
    header: String,
    value_ref: u32,
    element: usize,
    var_type: VarType,
}

pub fn run(args: Args) -> CliResult {
    if !(args.step.is_finite() && args.step > 0.0) {
        bail!("--step: must be a finite number > 0, got {}", args.step);
    }
    if !(args.stop_time.is_finite() && args.stop_time >= 0.0) {
        bail!(
            "--stop-time: must be a finite number >= 0, got {}",
            args.stop_time
        );
    }
    let steps = step_count(args.stop_time, args.step)?;
    let component = crate::catalog::resolve(&SearchPath::standard(None), &args.plugin)?;
    // Structural parameters first: they fix the lengths every other
    // setting is checked against (and setting one resets the arrays it sizes).
    let Split {
        structural: structure,
        others,
    } = split_structural(component.desc(), &args.sets)
        .map_err(|(set, e)| anyhow!("--set '{set}': {e}"))?;
    let component = component
        .with_structure(&structure)
        .map_err(|e| anyhow!("--set: {e}"))?;
    let desc = component.desc().clone();
    let mut inst = Instance::new(&component, "simulate")?;
    // The instance starts at the plugin's default structure: the
    // structural settings, set first, resize its arrays to `desc`'s.
    let structural = args
        .sets
        .iter()
        .filter(|s| !others.iter().any(|o| std::ptr::eq(*o, *s)));
    for set in structural.chain(others.iter().copied()) {
        assign(&mut inst, &desc, set).with_context(|| format!("--set '{set}'"))?;
    }
    let table = match &args.input {
        Some(path) => Some(InputTable::read(path, &desc)?),
        None => None,
    };
    if let (Some(table), Some(path)) = (&table, &args.input) {
        // A --set of an input that the table also sets holds only until
        // the table's first row: say so rather than let it vanish.
        for set in &args.sets {
            let name = set.split_once('=').map_or(set.as_str(), |(n, _)| n).trim();
            let Ok((var, element)) = desc.address(name) else {
                continue;
            };
            if var.causality == Causality::Input {
                if let Some(t0) = table.sets_from(var.value_ref, element) {
                    crate::say!(
                        "note: --set '{set}' holds only until t = {t0}: from then on {} sets '{name}'",
                        path.display()
                    );
                }
            }
        }
    }
    let columns = output_columns(&desc, &args.outputs)?;

    inst.enter_initialization(0.0)?;
    inst.exit_initialization()?;

    let mut out: Box<dyn Write> = match &args.output {
        Some(path) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(path)
                .with_context(|| format!("cannot create {}", path.display()))?,
        )),
        None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
    };
    let header: Vec<&str> = std::iter::once("time")
        .chain(columns.iter().map(|c| c.header.as_str()))
        .collect();
    writeln!(out, "{}", header.join(","))?;

    write_row(&mut out, &mut inst, &columns, 0.0)?;
    for k in 0..steps {
        let t = k as f64 * args.step;
        if let Some(table) = &table {
            table.apply(&mut inst, t)?;
        }
        let end = (k + 1) as f64 * args.step;
        if let Err(e) = inst.do_step(t, args.step) {
            // A component that asks to end the simulation ends the run
            // normally, with the row of the time it reached.
            let Some(reached) = inst.terminate_requested() else {
                return Err(e.into());
            };
            let reached = if (reached - end).abs() <= 1e-9 * args.step {
                end
            } else {
                reached
            };
            if reached > t {
                write_row(&mut out, &mut inst, &columns, reached)?;
            }
            out.flush()?;
            let _ = inst.terminate();
            eprintln!(
                "note: {} asked to end the simulation at t={reached}; the run stops there (step {} of {steps})",
                args.plugin,
                k + 1
            );
            return Ok(ExitCode::SUCCESS);
        }
        write_row(&mut out, &mut inst, &columns, end)?;
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

/// The most steps one `simulate` runs (one CSV row each): 10 million rows
/// are already a file of gigabytes.
pub const MAX_STEPS: u64 = 10_000_000;

/// The number of steps from 0 to `stop_time`, refused unless it is whole
/// (a run never silently stops elsewhere than asked) and within [`MAX_STEPS`].
fn step_count(stop_time: f64, step: f64) -> anyhow::Result<u64> {
    let n = stop_time / step;
    let whole = n.round();
    if (n - whole).abs() > 1e-9 * whole.max(1.0) {
        bail!(
            "--stop-time {stop_time} is not a whole number of steps of {step} s ({n} steps); \
             use --stop-time {} or {}",
            n.floor() * step,
            n.ceil() * step
        );
    }
    if whole > MAX_STEPS as f64 {
        bail!(
            "--stop-time {stop_time} with --step {step} is {whole:e} steps, more than the \
             {MAX_STEPS} one simulate runs; use a longer step or a shorter time"
        );
    }
    Ok(whole as u64)
}

/// Set one `--set` on the instance: its current values with the set
/// elements replaced, so `u[1]=…` keeps the other elements of `u`.
fn assign(inst: &mut Instance, desc: &ComponentDesc, set: &str) -> anyhow::Result<()> {
    let setting = Setting::parse(desc, set).map_err(|e| anyhow!(e))?;
    let length = desc
        .variables
        .iter()
        .find(|v| v.value_ref == setting.value_ref)
        .map_or(1, |v| v.length);
    match setting.value {
        Scalar::F64(_) => {
            let mut all = vec![0.0; length];
            inst.get_f64(&[setting.value_ref], &mut all)?;
            setting.fill_f64(&mut all);
            inst.set_f64(&[setting.value_ref], &all)?;
        }
        Scalar::I64(_) => {
            let mut all = vec![0; length];
            inst.get_i64(&[setting.value_ref], &mut all)?;
            setting.fill_i64(&mut all);
            inst.set_i64(&[setting.value_ref], &all)?;
        }
    }
    Ok(())
}

fn output_columns(desc: &ComponentDesc, selected: &[String]) -> anyhow::Result<Vec<Column>> {
    let column = |var: &VarDesc, element: usize| Column {
        header: if var.length == 1 {
            var.name.clone()
        } else {
            format!("{}[{element}]", var.name)
        },
        value_ref: var.value_ref,
        element,
        var_type: var.var_type,
    };
    let mut columns = Vec::new();
    if selected.is_empty() {
        for var in desc.with_causality(Causality::Output) {
            columns.extend((0..var.length).map(|i| column(var, i)));
        }
        return Ok(columns);
    }
    for name in selected {
        // The selectors of a scenario's nodes: `name`, `name[i]`, `name[a..b]`.
        let (var, elements) =
            crate::experiment::selection(desc, name).map_err(|e| anyhow!("--outputs: {e}"))?;
        columns.extend(elements.into_iter().map(|i| column(var, i)));
    }
    Ok(columns)
}

fn write_row(
    out: &mut dyn Write,
    inst: &mut Instance,
    columns: &[Column],
    t: f64,
) -> anyhow::Result<()> {
    write!(out, "{t:?}")?;
    // Read each variable once per row even when several of its elements are columns.
    let mut cache: Vec<(u32, Vec<f64>, Vec<i64>)> = Vec::new();
    for c in columns {
        let pos = match cache.iter().position(|(vr, _, _)| *vr == c.value_ref) {
            Some(p) => p,
            None => {
                let len = inst
                    .component()
                    .desc()
                    .variables
                    .iter()
                    .find(|v| v.value_ref == c.value_ref)
                    .map_or(1, |v| v.length);
                let (mut f, mut i) = (Vec::new(), Vec::new());
                match c.var_type {
                    VarType::F64 => {
                        f = vec![0.0; len];
                        inst.get_f64(&[c.value_ref], &mut f)?;
                    }
                    VarType::I64 => {
                        i = vec![0; len];
                        inst.get_i64(&[c.value_ref], &mut i)?;
                    }
                }
                cache.push((c.value_ref, f, i));
                cache.len() - 1
            }
        };
        match c.var_type {
            VarType::F64 => write!(out, ",{:?}", cache[pos].1[c.element])?,
            VarType::I64 => write!(out, ",{}", cache[pos].2[c.element])?,
        }
    }
    writeln!(out)?;
    Ok(())
}

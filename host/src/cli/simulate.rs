//! `physrc simulate`: drive one component with parameters and constant or
//! tabulated (zero-order-hold) inputs and write its outputs over time as CSV.

use super::CliResult;
use crate::plugin::{ComponentDesc, Instance, SearchPath, VarDesc};
use anyhow::{anyhow, bail, Context};
use physrc_abi::{Causality, VarType};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Plugin id (e.g. `delay-line`) or path to a plugin library.
    plugin: String,
    /// Set a parameter or a constant input: NAME=VALUE, NAME[i]=VALUE (0-based).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    sets: Vec<String>,
    /// Input table (CSV): first column `time`, then one column per input
    /// (`name` or `name[i]`); each row's values hold until the next row's time.
    #[arg(long, value_name = "FILE.csv")]
    input: Option<PathBuf>,
    /// Simulated time to stop at (s).
    #[arg(long, value_name = "T")]
    stop_time: f64,
    /// Communication step (s).
    #[arg(long, value_name = "H")]
    step: f64,
    /// Output columns to write (comma-separated `name` or `name[i]`); default: every output.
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
    let component = SearchPath::standard(None).resolve(&args.plugin)?;
    let mut sets = Vec::new();
    for set in &args.sets {
        let (name, value) = set
            .split_once('=')
            .ok_or_else(|| anyhow!("--set '{set}': expected NAME=VALUE"))?;
        sets.push((set, name, value));
    }
    // Structural parameters first: they fix the lengths every other
    // setting is checked against (and setting one resets the arrays it sizes).
    let structure = component
        .desc()
        .structure_from(sets.iter().map(|&(_, n, v)| (n, v)))
        .map_err(|e| anyhow!("--set: {e}"))?;
    let component = component
        .with_structure(&structure)
        .map_err(|e| anyhow!("--set: {e}"))?;
    let desc = component.desc().clone();
    let mut inst = Instance::new(&component, "simulate")?;
    sets.sort_by_key(|&(_, name, _)| desc.structural().all(|v| v.name != name.trim()));
    for (set, name, value) in sets {
        assign(&mut inst, &desc, name, value).with_context(|| format!("--set '{set}'"))?;
    }
    let table = match &args.input {
        Some(path) => Some(InputTable::read(path, &desc)?),
        None => None,
    };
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

    let steps = (args.stop_time / args.step).round() as u64;
    write_row(&mut out, &mut inst, &columns, 0.0)?;
    for k in 0..steps {
        let t = k as f64 * args.step;
        if let Some(table) = &table {
            table.apply(&mut inst, t)?;
        }
        inst.do_step(t, args.step)?;
        write_row(&mut out, &mut inst, &columns, (k + 1) as f64 * args.step)?;
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

/// Set one parameter or input (or one element of it) from text.
fn assign(
    inst: &mut Instance,
    desc: &ComponentDesc,
    name: &str,
    value: &str,
) -> anyhow::Result<()> {
    let (var, element) = desc.address(name).map_err(|e| anyhow!(e))?;
    if !matches!(var.causality, Causality::Parameter | Causality::Input) {
        bail!("'{}' is an {} and cannot be set", var.name, var.causality);
    }
    let value = value.trim();
    match var.var_type {
        VarType::F64 => {
            let v: f64 = value
                .parse()
                .map_err(|_| anyhow!("'{value}' is not a number"))?;
            let mut all = vec![0.0; var.length];
            inst.get_f64(&[var.value_ref], &mut all)?;
            fill(&mut all, element, v);
            inst.set_f64(&[var.value_ref], &all)?;
        }
        VarType::I64 => {
            let v: i64 = value
                .parse()
                .map_err(|_| anyhow!("'{value}' is not an integer ('{}' is i64)", var.name))?;
            let mut all = vec![0; var.length];
            inst.get_i64(&[var.value_ref], &mut all)?;
            fill(&mut all, element, v);
            inst.set_i64(&[var.value_ref], &all)?;
        }
    }
    Ok(())
}

/// Without an index, a value sets every element of an array.
fn fill<T: Copy>(all: &mut [T], element: Option<usize>, v: T) {
    match element {
        Some(i) => all[i] = v,
        None => all.iter_mut().for_each(|x| *x = v),
    }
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
        let (var, element) = desc.address(name).map_err(|e| anyhow!("--outputs: {e}"))?;
        match element {
            Some(i) => columns.push(column(var, i)),
            None => columns.extend((0..var.length).map(|i| column(var, i))),
        }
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

/// A zero-order-hold input table.
struct InputTable {
    /// (value_ref, element, length) per column.
    targets: Vec<(u32, usize, usize)>,
    times: Vec<f64>,
    rows: Vec<Vec<f64>>,
}

impl InputTable {
    fn read(path: &Path, desc: &ComponentDesc) -> anyhow::Result<InputTable> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let at = |line: usize| format!("{}:{line}", path.display());
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
        let (hline, header) = lines
            .next()
            .ok_or_else(|| anyhow!("{}: the table is empty", path.display()))?;
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        if names.first() != Some(&"time") {
            bail!(
                "{}: the first column must be 'time', got '{}'",
                at(hline + 1),
                names[0]
            );
        }
        let mut targets = Vec::new();
        for (col, name) in names.iter().enumerate().skip(1) {
            let (var, element) = desc
                .address(name)
                .map_err(|e| anyhow!("{} column {}: {e}", at(hline + 1), col + 1))?;
            if var.causality != Causality::Input || var.var_type != VarType::F64 {
                bail!(
                    "{} column {}: '{}' is not an f64 input",
                    at(hline + 1),
                    col + 1,
                    var.name
                );
            }
            if element.is_none() && var.length > 1 {
                bail!(
                    "{} column {}: '{}' is an array; name one element as {}[i]",
                    at(hline + 1),
                    col + 1,
                    var.name,
                    var.name
                );
            }
            targets.push((var.value_ref, element.unwrap_or(0), var.length));
        }
        let (mut times, mut rows) = (Vec::new(), Vec::new());
        for (lineno, line) in lines {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                bail!(
                    "{}: {} values, the header has {}",
                    at(lineno + 1),
                    cells.len(),
                    names.len()
                );
            }
            let mut values = Vec::with_capacity(cells.len());
            for (col, cell) in cells.iter().enumerate() {
                let v: f64 = cell.parse().map_err(|_| {
                    anyhow!(
                        "{} column {}: '{cell}' is not a number",
                        at(lineno + 1),
                        col + 1
                    )
                })?;
                if !v.is_finite() {
                    bail!(
                        "{} column {}: value must be finite",
                        at(lineno + 1),
                        col + 1
                    );
                }
                values.push(v);
            }
            if let Some(&last) = times.last() {
                if values[0] < last {
                    bail!(
                        "{}: time {} goes back from {last}",
                        at(lineno + 1),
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

    /// Set the inputs held at time `t`: the last row whose time is <= t.
    /// Before the first row nothing is set (start values hold).
    fn apply(&self, inst: &mut Instance, t: f64) -> anyhow::Result<()> {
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

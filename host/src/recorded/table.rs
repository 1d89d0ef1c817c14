//! A recording as named columns, whatever file it came from (CSV with a
//! header row, `.npy`, `.npz`), and the selection of the input and node
//! columns from it, with every problem located at file, column and row.

use super::npy::{self, Array};
use nalgebra::DMatrix;
use std::path::{Path, PathBuf};

/// A problem with a recording: the file, the column (or key) and the row
/// it concerns where there is one, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct DataError {
    pub file: PathBuf,
    pub column: Option<String>,
    /// 1-based data row (the header of a CSV is not counted).
    pub row: Option<usize>,
    pub reason: String,
}

impl std::fmt::Display for DataError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(c) = &self.column {
            write!(f, ": column `{c}`")?;
        }
        if let Some(r) = self.row {
            write!(f, ", row {r}")?;
        }
        write!(f, ": {}", self.reason)
    }
}

impl std::error::Error for DataError {}

/// One column: numbers, or (a CSV column that is not all numbers) text.
#[derive(Debug, Clone)]
pub struct Column {
    pub name: String,
    /// For a column of a 2-D array, the array's name: naming the array
    /// selects all its columns.
    pub array: Option<String>,
    pub values: Vec<f64>,
    /// The first cell that is not a number (1-based row, text), if any.
    pub not_a_number: Option<(usize, String)>,
    /// The cells as written, for text columns (a dump's `phase`).
    pub text: Option<Vec<String>>,
}

/// Every column of one file, all of the same length.
#[derive(Debug, Clone)]
pub struct Table {
    pub file: PathBuf,
    pub rows: usize,
    pub columns: Vec<Column>,
}

impl Table {
    pub fn error(&self, column: Option<&str>, row: Option<usize>, reason: String) -> DataError {
        DataError {
            file: self.file.clone(),
            column: column.map(str::to_string),
            row,
            reason,
        }
    }

    /// Reads a CSV (by default), `.npy` or `.npz` file.
    pub fn load(path: &Path) -> Result<Table, DataError> {
        let fail = |reason: String| DataError {
            file: path.to_path_buf(),
            column: None,
            row: None,
            reason,
        };
        // Only a regular file within the data limit: a FIFO or /dev/zero is
        // refused at once (files.rs).
        let bytes = crate::files::read_regular(path, crate::files::MAX_DATA_BYTES)
            .map_err(|e| fail(format!("cannot read the file: {e}")))?;
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        let columns = match ext.as_str() {
            "npy" => {
                let array = npy::parse(&bytes).map_err(fail)?;
                array_columns(None, array).map_err(fail)?
            }
            "npz" => {
                let mut columns = Vec::new();
                for (name, array) in npy::read_npz(&bytes).map_err(fail)? {
                    columns.extend(
                        array_columns(Some(&name), array)
                            .map_err(|e| fail(format!("array `{name}`: {e}")))?,
                    );
                }
                columns
            }
            _ => csv_columns(&bytes).map_err(|(row, reason)| DataError {
                file: path.to_path_buf(),
                column: None,
                row,
                reason,
            })?,
        };
        let table = Table {
            file: path.to_path_buf(),
            rows: columns.first().map_or(0, |c| c.values.len()),
            columns,
        };
        // Arrays of an .npz may differ in length; a selection checks the
        // lengths of the columns it uses (a `node_names` array is no data).
        Ok(table)
    }

    pub fn names(&self) -> Vec<&str> {
        self.columns.iter().map(|c| c.name.as_str()).collect()
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// The columns `pattern` names: a column, every column of a 2-D array,
    /// or a pattern with `*` (any run of characters) and `?` (one character).
    pub fn matching(&self, pattern: &str) -> Vec<&Column> {
        if let Some(c) = self.column(pattern) {
            return vec![c];
        }
        let of_array: Vec<&Column> = self
            .columns
            .iter()
            .filter(|c| c.array.as_deref() == Some(pattern))
            .collect();
        if !of_array.is_empty() {
            return of_array;
        }
        if pattern.contains(['*', '?']) {
            return self
                .columns
                .iter()
                .filter(|c| c.text.is_none() && glob(pattern, &c.name))
                .collect();
        }
        Vec::new()
    }

    /// A numeric column that must exist and be finite throughout.
    pub fn numbers(&self, name: &str, key: &str) -> Result<&Column, DataError> {
        let column = self.column(name).ok_or_else(|| {
            self.error(
                Some(name),
                None,
                format!(
                    "no such column (for {key}); the file has {}",
                    list(&self.names())
                ),
            )
        })?;
        self.check_finite(column)?;
        Ok(column)
    }

    pub fn check_finite(&self, column: &Column) -> Result<(), DataError> {
        if let Some((row, text)) = &column.not_a_number {
            return Err(self.error(
                Some(&column.name),
                Some(*row),
                format!("'{text}' is not a number"),
            ));
        }
        if let Some(i) = column.values.iter().position(|v| !v.is_finite()) {
            return Err(self.error(
                Some(&column.name),
                Some(i + 1),
                format!(
                    "the value is {} (every value must be finite)",
                    column.values[i]
                ),
            ));
        }
        Ok(())
    }
}

/// A short list of names for an error message.
pub fn list(names: &[&str]) -> String {
    const SHOWN: usize = 12;
    let mut s = names
        .iter()
        .take(SHOWN)
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > SHOWN {
        s.push_str(&format!(" and {} more", names.len() - SHOWN));
    }
    if names.is_empty() {
        s = "no columns".into();
    }
    s
}

/// `*` and `?` wildcard matching of a whole name.
pub fn glob(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    // Classic two-pointer match with backtracking to the last `*`.
    let (mut i, mut j, mut star, mut mark) = (0, 0, None, 0);
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(s) = star {
            i = s + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

/// The columns of one array: a 1-D array is one column named after it (or
/// `0` for a bare `.npy`), a 2-D array of K rows × N columns is N columns
/// `name[0]` … `name[N-1]` (`0` … `N-1` for a bare `.npy`).
fn array_columns(name: Option<&str>, array: Array) -> Result<Vec<Column>, String> {
    let column = |label: String, array: Option<String>, values: Vec<f64>| Column {
        name: label,
        array,
        values,
        not_a_number: None,
        text: None,
    };
    match array {
        Array::Strings { shape, values } => Ok(vec![Column {
            name: name.unwrap_or("0").to_string(),
            array: None,
            values: vec![f64::NAN; shape.first().copied().unwrap_or(0)],
            not_a_number: values.first().map(|v| (1, v.clone())),
            text: Some(values),
        }]),
        Array::Numbers { shape, values } => match shape.as_slice() {
            [] => Ok(vec![column(name.unwrap_or("0").into(), None, values)]),
            [_] => Ok(vec![column(name.unwrap_or("0").into(), None, values)]),
            [rows, cols] => Ok((0..*cols)
                .map(|j| {
                    let label = match name {
                        Some(n) => format!("{n}[{j}]"),
                        None => j.to_string(),
                    };
                    let values = (0..*rows).map(|i| values[i * cols + j]).collect();
                    column(label, name.map(str::to_string), values)
                })
                .collect()),
            dims => Err(format!(
                "has {} dimensions; a recording holds 1-D (one column) or 2-D (rows × columns) \
                 arrays",
                dims.len()
            )),
        },
    }
}

/// Columns of a CSV with a header row; on error the 1-based data row.
fn csv_columns(bytes: &[u8]) -> Result<Vec<Column>, (Option<usize>, String)> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(bytes);
    let header = reader
        .headers()
        .map_err(|e| (None, format!("cannot read the CSV header: {e}")))?
        .clone();
    if header.is_empty() {
        return Err((None, "the CSV has no header row".into()));
    }
    let mut seen = std::collections::BTreeSet::new();
    for name in header.iter() {
        if !seen.insert(name) {
            return Err((None, format!("the header names column `{name}` twice")));
        }
    }
    let mut columns: Vec<Column> = header
        .iter()
        .map(|name| Column {
            name: name.to_string(),
            array: None,
            values: Vec::new(),
            not_a_number: None,
            text: None,
        })
        .collect();
    let mut texts: Vec<Vec<String>> = vec![Vec::new(); columns.len()];
    for (i, record) in reader.records().enumerate() {
        let row = i + 1;
        let record = record.map_err(|e| (Some(row), format!("cannot read the row: {e}")))?;
        if record.len() != columns.len() {
            return Err((
                Some(row),
                format!("has {} fields, the header {}", record.len(), columns.len()),
            ));
        }
        for ((column, text), cell) in columns.iter_mut().zip(texts.iter_mut()).zip(record.iter()) {
            let value = match cell.parse::<f64>() {
                Ok(v) => v,
                Err(_) => {
                    if column.not_a_number.is_none() {
                        column.not_a_number = Some((row, cell.to_string()));
                    }
                    f64::NAN
                }
            };
            column.values.push(value);
            text.push(cell.to_string());
        }
    }
    for (column, text) in columns.iter_mut().zip(texts) {
        if column.not_a_number.is_some() {
            column.text = Some(text);
        }
    }
    Ok(columns)
}

/// What a recording gives the readout: u_k and the node samples of step k.
#[derive(Debug, Clone)]
pub struct Recording {
    pub u: Vec<f64>,
    /// Row k: the S samples of every node during step k, sample-major (as
    /// the simulated path lays them out).
    pub nodes: DMatrix<f64>,
    /// One name per node (not per sample).
    pub node_names: Vec<String>,
}

/// How to read a recording: the same fields as the scenario's `[data]`.
#[derive(Debug, Clone)]
pub struct Selection<'a> {
    pub input: &'a str,
    pub nodes: &'a [String],
    pub time: Option<&'a str>,
    pub samples_per_step: usize,
}

/// Picks the input and node columns; S node rows per input sample.
pub fn select(table: &Table, how: &Selection) -> Result<Recording, DataError> {
    let s = how.samples_per_step.max(1);
    let input = table.numbers(how.input, "the input")?;
    let rows = input.values.len();
    let mut nodes: Vec<&Column> = Vec::new();
    for pattern in how.nodes {
        let found = table.matching(pattern);
        if found.is_empty() {
            return Err(table.error(
                Some(pattern),
                None,
                format!(
                    "no column matches these nodes; the file has {}",
                    list(&table.names())
                ),
            ));
        }
        for column in found {
            if nodes.iter().any(|c| c.name == column.name) {
                return Err(table.error(
                    Some(&column.name),
                    None,
                    format!("is selected twice as a node (by `{pattern}` and before)"),
                ));
            }
            if column.name == input.name {
                return Err(table.error(
                    Some(&column.name),
                    None,
                    "is the input; a node cannot be the input itself".into(),
                ));
            }
            table.check_finite(column)?;
            if column.values.len() != rows {
                return Err(table.error(
                    Some(&column.name),
                    None,
                    format!("has {} rows, the input {rows}", column.values.len()),
                ));
            }
            nodes.push(column);
        }
    }
    if let Some(time) = how.time {
        let t = table.numbers(time, "the time")?;
        if let Some(i) = t.values.windows(2).position(|w| w[1] <= w[0]) {
            return Err(table.error(
                Some(time),
                Some(i + 2),
                format!(
                    "time does not increase: {} after {} (rows must be in time order)",
                    t.values[i + 1],
                    t.values[i]
                ),
            ));
        }
    }
    if rows % s != 0 {
        return Err(table.error(
            None,
            None,
            format!("{rows} rows do not split into steps of samples_per_step = {s} rows"),
        ));
    }
    let steps = rows / s;
    let mut u = Vec::with_capacity(steps);
    for k in 0..steps {
        let held = input.values[k * s];
        if let Some(j) = (1..s).find(|&j| input.values[k * s + j] != held) {
            return Err(table.error(
                Some(how.input),
                Some(k * s + j + 1),
                format!(
                    "the input changes within a step of {s} rows ({} after {held}); the input \
                     must be held for samples_per_step rows",
                    input.values[k * s + j]
                ),
            ));
        }
        u.push(held);
    }
    let n = nodes.len();
    let matrix = DMatrix::from_fn(steps, s * n, |k, c| nodes[c % n].values[k * s + c / n]);
    Ok(Recording {
        u,
        nodes: matrix,
        node_names: nodes.iter().map(|c| c.name.clone()).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Table {
        Table {
            file: "rec.csv".into(),
            rows: 0,
            columns: csv_columns(text.as_bytes()).unwrap(),
        }
    }

    fn pick<'a>(input: &'a str, nodes: &'a [String], s: usize) -> Selection<'a> {
        Selection {
            input,
            nodes,
            time: Some("t"),
            samples_per_step: s,
        }
    }

    #[test]
    fn samples_of_a_step_are_laid_out_sample_major() {
        let t = table("t,u,a,b\n0,1,10,20\n1,1,11,21\n2,5,12,22\n3,5,13,23\n");
        let nodes = vec!["a".to_string(), "b".to_string()];
        let r = select(&t, &pick("u", &nodes, 2)).unwrap();
        assert_eq!(r.u, vec![1.0, 5.0]);
        assert_eq!(
            r.nodes.row(0).iter().copied().collect::<Vec<_>>(),
            [10.0, 20.0, 11.0, 21.0]
        );
        assert_eq!(
            r.nodes.row(1).iter().copied().collect::<Vec<_>>(),
            [12.0, 22.0, 13.0, 23.0]
        );
    }

    #[test]
    fn patterns_select_columns_in_file_order() {
        let t = table("t,u,x1,x2,y\n0,1,2,3,4\n");
        let r = select(&t, &pick("u", &["x*".to_string()], 1)).unwrap();
        assert_eq!(r.node_names, ["x1", "x2"]);
        assert!(glob("x?", "x1") && !glob("x?", "x10") && glob("*", "") && glob("a*b*c", "aXbYc"));
    }

    #[test]
    fn bad_recordings_are_located() {
        let nodes = vec!["a".to_string()];
        let e = select(&table("t,u,a\n0,1,2\n1,1,nan\n"), &pick("u", &nodes, 1)).unwrap_err();
        assert_eq!((e.column.as_deref(), e.row), (Some("a"), Some(2)));
        let e = select(&table("t,u,a\n0,1,2\n1,1,x\n"), &pick("u", &nodes, 1)).unwrap_err();
        assert!(
            e.to_string()
                .contains("rec.csv: column `a`, row 2: 'x' is not a number"),
            "{e}"
        );
        let e = select(&table("t,v,a\n0,1,2\n"), &pick("u", &nodes, 1)).unwrap_err();
        assert!(e.to_string().contains("column `u`: no such column"), "{e}");
        let e = select(&table("t,u,b\n0,1,2\n"), &pick("u", &nodes, 1)).unwrap_err();
        assert!(
            e.to_string().contains("column `a`: no column matches"),
            "{e}"
        );
        let e = select(
            &table("t,u,a\n0,1,2\n2,1,2\n1,1,2\n"),
            &pick("u", &nodes, 1),
        )
        .unwrap_err();
        assert_eq!((e.column.as_deref(), e.row), (Some("t"), Some(3)));
        assert!(e.reason.contains("does not increase"));
        let e = select(&table("t,u,a\n0,1,2\n1,2,2\n"), &pick("u", &nodes, 2)).unwrap_err();
        assert_eq!((e.column.as_deref(), e.row), (Some("u"), Some(2)));
        let e = select(
            &table("t,u,a\n0,1,2\n1,1,2\n2,1,2\n"),
            &pick("u", &nodes, 2),
        )
        .unwrap_err();
        assert!(e.reason.contains("do not split"), "{e}");
    }
}

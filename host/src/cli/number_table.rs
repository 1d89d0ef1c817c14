//! A CSV file of numbers under a header row, as `physrc simulate` reads its
//! input table and `physrc plot` its data. Read with the `csv` crate, so
//! quoted headers and cells and a UTF-8 byte-order mark (as spreadsheet
//! tools and pandas write them) read like plain ones; `#` starts a comment
//! line, blank lines are skipped, and every error names the file and line.

use anyhow::{anyhow, bail};
use std::path::Path;

/// The header and the rows of numbers, each with its line in the file.
pub struct NumberTable {
    pub header: Vec<String>,
    pub header_line: u64,
    pub rows: Vec<(u64, Vec<f64>)>,
}

/// A cell as an error shows it: a huge one (a corrupt file) is cut, so
/// the message stays one readable line.
fn shown(cell: &str) -> String {
    const MAX: usize = 60;
    if cell.chars().count() <= MAX {
        return cell.to_string();
    }
    let cut: String = cell.chars().take(MAX).collect();
    format!("{cut}… ({} bytes)", cell.len())
}

impl NumberTable {
    /// Parse `bytes`, the contents of `path` (named in errors). Every row has
    /// as many cells as the header, and every cell is a number.
    pub fn parse(path: &Path, bytes: &[u8]) -> anyhow::Result<NumberTable> {
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        let at = |line: u64| format!("{}:{line}", path.display());
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(bytes);
        // The reader's own line numbers skip comment lines, and a record's
        // position is where the reader began, before the comment and blank
        // lines it passed over: count lines from the byte offsets (records
        // come in file order), then step over those skipped lines.
        let mut counted = (0usize, 1u64);
        let mut line_of = |byte: u64| {
            let mut byte = (byte as usize).min(bytes.len()).max(counted.0);
            counted.1 += bytes[counted.0..byte]
                .iter()
                .filter(|&&b| b == b'\n')
                .count() as u64;
            loop {
                let rest = &bytes[byte..];
                let end = rest.iter().position(|&b| b == b'\n');
                let text = String::from_utf8_lossy(&rest[..end.unwrap_or(rest.len())]);
                let skipped = text.trim().is_empty() || text.trim_start().starts_with('#');
                match end {
                    Some(end) if skipped => {
                        byte += end + 1;
                        counted.1 += 1;
                    }
                    _ => break,
                }
            }
            counted.0 = byte;
            counted.1
        };
        // A row of one empty cell is a blank line, whatever the reader makes of it.
        let mut records = reader.records().filter(|r| match r {
            Ok(r) => !r.iter().all(str::is_empty),
            Err(_) => true,
        });
        let mut next = || -> anyhow::Result<Option<(u64, csv::StringRecord)>> {
            match records.next() {
                None => Ok(None),
                Some(Ok(r)) => Ok(Some((line_of(r.position().map_or(0, |p| p.byte())), r))),
                Some(Err(e)) => {
                    let line = line_of(e.position().map_or(0, |p| p.byte()));
                    Err(anyhow!("{}: not CSV: {e}", at(line)))
                }
            }
        };
        let Some((header_line, header)) = next()? else {
            bail!("{}: the table is empty", path.display());
        };
        let header: Vec<String> = header.iter().map(str::to_string).collect();
        // Two columns of one name would set (or plot) one variable twice.
        for (col, name) in header.iter().enumerate() {
            if let Some(first) = header[..col].iter().position(|h| h == name) {
                bail!(
                    "{} column {}: '{}' repeats column {}",
                    at(header_line),
                    col + 1,
                    shown(name),
                    first + 1
                );
            }
        }
        let mut rows = Vec::new();
        while let Some((line, record)) = next()? {
            if record.len() != header.len() {
                bail!(
                    "{}: {} values, the header has {}",
                    at(line),
                    record.len(),
                    header.len()
                );
            }
            let mut values = Vec::with_capacity(record.len());
            for (col, cell) in record.iter().enumerate() {
                values.push(cell.parse::<f64>().map_err(|_| {
                    anyhow!(
                        "{} column {}: '{}' is not a number",
                        at(line),
                        col + 1,
                        shown(cell)
                    )
                })?);
            }
            rows.push((line, values));
        }
        Ok(NumberTable {
            header,
            header_line,
            rows,
        })
    }

    /// Read and parse the file at `path`.
    pub fn read(path: &Path) -> anyhow::Result<NumberTable> {
        let bytes = crate::files::read_regular(path, crate::files::MAX_DATA_BYTES)
            .map_err(|e| anyhow!("cannot read {}: {e}", path.display()))?;
        NumberTable::parse(path, &bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::NumberTable;
    use std::path::Path;

    #[test]
    fn quotes_a_byte_order_mark_comments_and_blank_lines_read_like_plain_csv() {
        let text = "\u{feff}\"time\",\"u\"\n# a comment\n\n0,1\n\"1\",2.5\n";
        let t = NumberTable::parse(Path::new("u.csv"), text.as_bytes()).unwrap();
        assert_eq!(t.header, ["time", "u"]);
        assert_eq!(t.header_line, 1);
        assert_eq!(t.rows, [(4, vec![0.0, 1.0]), (5, vec![1.0, 2.5])]);
    }

    #[test]
    fn a_short_row_or_a_word_is_refused_at_its_line() {
        let short = NumberTable::parse(Path::new("u.csv"), b"time,u\n0,1\n1\n");
        assert_eq!(
            short.err().unwrap().to_string(),
            "u.csv:3: 1 values, the header has 2"
        );
        let word = NumberTable::parse(Path::new("u.csv"), b"time,u\n0,one\n");
        assert_eq!(
            word.err().unwrap().to_string(),
            "u.csv:2 column 2: 'one' is not a number"
        );
    }

    #[test]
    fn a_repeated_column_is_refused_and_a_huge_cell_is_cut_in_the_error() {
        let twice = NumberTable::parse(Path::new("u.csv"), b"time,u,u\n0,1,2\n");
        assert_eq!(
            twice.err().unwrap().to_string(),
            "u.csv:1 column 3: 'u' repeats column 2"
        );
        let huge = format!("time,u\n0,{}\n", "x".repeat(1 << 20));
        let e = NumberTable::parse(Path::new("u.csv"), huge.as_bytes())
            .err()
            .unwrap()
            .to_string();
        assert!(e.len() < 200, "{} bytes", e.len());
        assert!(e.contains("(1048576 bytes)' is not a number"), "{e}");
    }
}

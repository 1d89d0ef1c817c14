//! The NumPy `.npy` format (versions 1–3) and `.npz` archives of them, read
//! and written by the host itself so recordings, dumps and saved readouts
//! need no Python to produce or consume (docs/recordings.md).
//! Only what numpy writes for plain arrays is read: little-endian floats
//! and integers, booleans, fixed-width unicode strings, C or Fortran order.

use std::io::{Read, Write};

/// One array: its shape and its elements in C (row-major) order.
#[derive(Debug, Clone, PartialEq)]
pub enum Array {
    Numbers {
        shape: Vec<usize>,
        values: Vec<f64>,
    },
    Strings {
        shape: Vec<usize>,
        values: Vec<String>,
    },
}

impl Array {
    pub fn shape(&self) -> &[usize] {
        match self {
            Array::Numbers { shape, .. } | Array::Strings { shape, .. } => shape,
        }
    }
}

const MAGIC: &[u8] = b"\x93NUMPY";

/// Parses one `.npy` file's bytes.
pub fn parse(bytes: &[u8]) -> Result<Array, String> {
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return Err("not a .npy array (no \\x93NUMPY magic)".into());
    }
    let major = bytes[6];
    let (header_len, start) = match major {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        _ => return Err(format!(".npy format version {major} is not supported")),
    };
    let header = bytes
        .get(start..start + header_len)
        .ok_or("the .npy header is cut short")?;
    let header = std::str::from_utf8(header).map_err(|_| "the .npy header is not text")?;
    let descr = dict_value(header, "descr").ok_or("the .npy header has no 'descr'")?;
    let fortran = dict_value(header, "fortran_order").ok_or("no 'fortran_order'")?;
    let shape_text = dict_value(header, "shape").ok_or("the .npy header has no 'shape'")?;
    let shape: Vec<usize> = shape_text
        .trim_matches(|c| c == '(' || c == ')')
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<usize>()
                .map_err(|_| format!("bad shape {shape_text}"))
        })
        .collect::<Result<_, _>>()?;
    let count: usize = shape.iter().product();
    let body = &bytes[start + header_len..];
    let descr = descr.trim_matches(|c| c == '\'' || c == '"');
    let (order, kind, width) = split_descr(descr)?;
    if order == '>' && width > 1 {
        return Err(format!("big-endian dtype '{descr}' is not supported"));
    }
    if body.len() < count * width {
        return Err(format!(
            "the data is cut short: {} bytes for {count} elements of '{descr}'",
            body.len()
        ));
    }
    let chunk = |i: usize| &body[i * width..(i + 1) * width];
    let mut array = match kind {
        'f' | 'i' | 'u' | 'b' => {
            let values = (0..count)
                .map(|i| number(kind, chunk(i)))
                .collect::<Result<Vec<f64>, String>>()
                .map_err(|e| format!("dtype '{descr}': {e}"))?;
            Array::Numbers {
                shape: shape.clone(),
                values,
            }
        }
        'U' => {
            let values = (0..count)
                .map(|i| {
                    chunk(i)
                        .chunks(4)
                        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                        .take_while(|&c| c != 0)
                        .map(|c| char::from_u32(c).unwrap_or('\u{fffd}'))
                        .collect()
                })
                .collect();
            Array::Strings {
                shape: shape.clone(),
                values,
            }
        }
        _ => return Err(format!("dtype '{descr}' is not supported")),
    };
    if fortran.trim() == "True" && shape.len() > 1 {
        array = to_c_order(array);
    }
    Ok(array)
}

/// Width in bytes of one element of a dtype like `<f8` or `<U12` (a
/// unicode character is 4 bytes).
fn split_descr(descr: &str) -> Result<(char, char, usize), String> {
    let mut chars = descr.chars();
    let order = chars.next().ok_or("empty dtype")?;
    let kind = chars.next().ok_or("dtype without a kind")?;
    let n: usize = chars
        .as_str()
        .parse()
        .map_err(|_| format!("dtype '{descr}' is not supported"))?;
    Ok((order, kind, if kind == 'U' { 4 * n } else { n }))
}

fn number(kind: char, b: &[u8]) -> Result<f64, String> {
    Ok(match (kind, b.len()) {
        ('f', 8) => f64::from_le_bytes(b.try_into().unwrap()),
        ('f', 4) => f32::from_le_bytes(b.try_into().unwrap()) as f64,
        ('i', 8) => i64::from_le_bytes(b.try_into().unwrap()) as f64,
        ('i', 4) => i32::from_le_bytes(b.try_into().unwrap()) as f64,
        ('i', 2) => i16::from_le_bytes(b.try_into().unwrap()) as f64,
        ('i', 1) => b[0] as i8 as f64,
        ('u', 8) => u64::from_le_bytes(b.try_into().unwrap()) as f64,
        ('u', 4) => u32::from_le_bytes(b.try_into().unwrap()) as f64,
        ('u', 2) => u16::from_le_bytes(b.try_into().unwrap()) as f64,
        ('u', 1) | ('b', 1) => b[0] as f64,
        _ => return Err("element width not supported".into()),
    })
}

/// The text after `'key':` up to the next top-level comma of the header dict.
fn dict_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let at = header
        .find(&format!("'{key}'"))
        .or_else(|| header.find(&format!("\"{key}\"")))?;
    let rest = &header[at + key.len() + 2..];
    let rest = rest.trim_start().strip_prefix(':')?.trim_start();
    let mut depth = 0;
    for (i, c) in rest.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            ',' | '}' if depth == 0 => return Some(rest[..i].trim()),
            _ => {}
        }
    }
    None
}

fn to_c_order(array: Array) -> Array {
    // Fortran order reverses which index runs fastest: element (i, j, …)
    // sits at the position of the reversed index in C order.
    fn permute<T: Clone>(shape: &[usize], values: &[T]) -> Vec<T> {
        let count = values.len();
        let mut out = Vec::with_capacity(count);
        let mut index = vec![0usize; shape.len()];
        for _ in 0..count {
            let mut offset = 0;
            let mut stride = 1;
            for (d, &i) in index.iter().enumerate() {
                offset += i * stride;
                stride *= shape[d];
            }
            out.push(values[offset].clone());
            for d in (0..shape.len()).rev() {
                index[d] += 1;
                if index[d] < shape[d] {
                    break;
                }
                index[d] = 0;
            }
        }
        out
    }
    match array {
        Array::Numbers { shape, values } => Array::Numbers {
            values: permute(&shape, &values),
            shape,
        },
        Array::Strings { shape, values } => Array::Strings {
            values: permute(&shape, &values),
            shape,
        },
    }
}

/// The bytes of a `.npy` file (version 1.0, C order): f8 numbers or
/// fixed-width unicode strings.
pub fn encode(array: &Array) -> Vec<u8> {
    let (descr, body) = match array {
        Array::Numbers { values, .. } => (
            "<f8".to_string(),
            values
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect::<Vec<u8>>(),
        ),
        Array::Strings { values, .. } => {
            let width = values
                .iter()
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
                .max(1);
            let mut body = Vec::with_capacity(values.len() * width * 4);
            for s in values {
                let n = s.chars().count();
                body.extend(s.chars().flat_map(|c| (c as u32).to_le_bytes()));
                body.resize(body.len() + (width - n) * 4, 0);
            }
            (format!("<U{width}"), body)
        }
    };
    let shape = match array.shape() {
        [n] => format!("({n},)"),
        dims => format!(
            "({})",
            dims.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    // numpy pads the header with spaces so the data starts 64-byte aligned.
    let unpadded = MAGIC.len() + 4 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + body.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(&body);
    out
}

/// Every array of an `.npz` archive, by name (without `.npy`), in archive order.
pub fn read_npz(bytes: &[u8]) -> Result<Vec<(String, Array)>, String> {
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| format!("not an .npz (zip) archive: {e}"))?;
    let mut arrays = Vec::new();
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| e.to_string())?;
        let name = entry.name().map_err(|e| e.to_string())?.to_string();
        let mut data = Vec::new();
        entry
            .read_to_end(&mut data)
            .map_err(|e| format!("cannot read {name}: {e}"))?;
        let array = parse(&data).map_err(|e| format!("array {name}: {e}"))?;
        arrays.push((
            name.strip_suffix(".npy").unwrap_or(&name).to_string(),
            array,
        ));
    }
    Ok(arrays)
}

/// Writes `arrays` as an uncompressed `.npz`, built in memory and written
/// whole through the output folder's atomic write (no link followed, a
/// reader never sees half an archive).
pub fn write_npz(path: &std::path::Path, arrays: &[(&str, Array)]) -> std::io::Result<()> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, array) in arrays {
        zip.start_file(format!("{name}.npy"), options)
            .map_err(std::io::Error::other)?;
        zip.write_all(&encode(array))?;
    }
    let bytes = zip.finish().map_err(std::io::Error::other)?.into_inner();
    crate::files::write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_survive_a_round_trip_bit_for_bit() {
        let numbers = Array::Numbers {
            shape: vec![2, 3],
            values: vec![0.1, -2.5, 1e-300, f64::MAX, 3.0, -0.0],
        };
        assert_eq!(parse(&encode(&numbers)).unwrap(), numbers);
        let strings = Array::Strings {
            shape: vec![3],
            values: vec!["x[0]".into(), "tip".into(), "größe".into()],
        };
        assert_eq!(parse(&encode(&strings)).unwrap(), strings);
        let bytes = encode(&numbers);
        assert_eq!(bytes.iter().position(|&b| b == b'\n').unwrap() % 64, 63);
    }

    #[test]
    fn fortran_order_and_other_dtypes_are_read() {
        // A 2 × 3 int32 array [[1,2,3],[4,5,6]] stored column-major.
        let header = "{'descr': '<i4', 'fortran_order': True, 'shape': (2, 3), }";
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&[1, 0]);
        bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
        bytes.extend_from_slice(header.as_bytes());
        for v in [1i32, 4, 2, 5, 3, 6] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let expect = Array::Numbers {
            shape: vec![2, 3],
            values: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        };
        assert_eq!(parse(&bytes).unwrap(), expect);
    }

    #[test]
    fn broken_files_are_refused_with_a_reason() {
        assert!(parse(b"hello world").unwrap_err().contains("magic"));
        let mut cut = encode(&Array::Numbers {
            shape: vec![4],
            values: vec![1.0; 4],
        });
        cut.truncate(cut.len() - 8);
        assert!(parse(&cut).unwrap_err().contains("cut short"));
    }
}

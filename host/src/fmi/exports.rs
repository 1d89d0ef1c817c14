//! Reading what a shared library exports, without loading it: the dynamic
//! symbols of an ELF file, the export directory of a PE (Windows) DLL and
//! the external symbols of a Mach-O (macOS) dylib, plus the glibc versions
//! an ELF file needs. `physrc fmu export --add-binary` uses it to check that
//! a binary built on another machine is a library for the platform it is
//! packed for and exports the FMI functions the FMU needs, and to say which
//! glibc the packed Linux binary requires (docs/architecture.md, "Portable
//! FMU binaries").

use std::collections::BTreeSet;

/// The kind of file and the processor it is for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Library {
    /// "ELF", "PE" or "Mach-O".
    pub format: &'static str,
    /// The FMI 3.0 architecture name (`x86_64`, `x86`, `aarch64`), or the raw machine code.
    pub arch: String,
    /// Names of the exported functions (Mach-O's leading `_` removed).
    pub exports: BTreeSet<String>,
    /// ELF: the highest `GLIBC_x.y` version the file needs, if any.
    pub glibc: Option<(u32, u32)>,
}

fn u16_at(b: &[u8], at: usize) -> Result<u16, String> {
    b.get(at..at + 2)
        .map(|s| u16::from_le_bytes([s[0], s[1]]))
        .ok_or_else(|| format!("truncated at byte {at}"))
}

fn u32_at(b: &[u8], at: usize) -> Result<u32, String> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes(s.try_into().expect("4 bytes")))
        .ok_or_else(|| format!("truncated at byte {at}"))
}

fn u64_at(b: &[u8], at: usize) -> Result<u64, String> {
    b.get(at..at + 8)
        .map(|s| u64::from_le_bytes(s.try_into().expect("8 bytes")))
        .ok_or_else(|| format!("truncated at byte {at}"))
}

/// The NUL-terminated string at `at`.
fn c_str(b: &[u8], at: usize) -> Result<String, String> {
    let rest = b
        .get(at..)
        .ok_or_else(|| format!("string offset {at} outside the file"))?;
    let end = rest
        .iter()
        .position(|&c| c == 0)
        .ok_or_else(|| format!("unterminated string at byte {at}"))?;
    Ok(String::from_utf8_lossy(&rest[..end]).into_owned())
}

/// Read `bytes` as a shared library of any of the three formats.
pub fn read(bytes: &[u8]) -> Result<Library, String> {
    match bytes.get(..4) {
        Some([0x7f, b'E', b'L', b'F']) => elf(bytes),
        Some([b'M', b'Z', ..]) => pe(bytes),
        Some([0xcf, 0xfa, 0xed, 0xfe]) => macho(bytes),
        Some([0xca, 0xfe, 0xba, 0xbe]) => Err(
            "a universal (fat) Mach-O file; give each architecture's dylib separately (lipo -thin)"
                .into(),
        ),
        Some([0xce, 0xfa, 0xed, 0xfe]) => {
            Err("a 32-bit Mach-O file; FMI has no such platform".into())
        }
        _ => Err("not a shared library (no ELF, PE or 64-bit Mach-O header)".into()),
    }
}

fn elf(b: &[u8]) -> Result<Library, String> {
    let wide = match b.get(4) {
        Some(1) => false,
        Some(2) => true,
        _ => return Err("ELF file of unknown class".into()),
    };
    if b.get(5) != Some(&1) {
        return Err("big-endian ELF file; no FMI platform uses one".into());
    }
    let machine = u16_at(b, 18)?;
    let arch = match machine {
        62 => "x86_64".to_string(),
        3 => "x86".to_string(),
        183 => "aarch64".to_string(),
        m => format!("ELF machine {m}"),
    };
    // Section headers: offset, entry size, count.
    let (shoff, shentsize, shnum) = if wide {
        (
            u64_at(b, 0x28)? as usize,
            u16_at(b, 0x3a)? as usize,
            u16_at(b, 0x3c)? as usize,
        )
    } else {
        (
            u32_at(b, 0x20)? as usize,
            u16_at(b, 0x2e)? as usize,
            u16_at(b, 0x30)? as usize,
        )
    };
    struct Section {
        kind: u32,
        offset: usize,
        size: usize,
        link: usize,
        entsize: usize,
    }
    let mut sections = Vec::with_capacity(shnum);
    for k in 0..shnum {
        let h = shoff + k * shentsize;
        sections.push(if wide {
            Section {
                kind: u32_at(b, h + 4)?,
                offset: u64_at(b, h + 0x18)? as usize,
                size: u64_at(b, h + 0x20)? as usize,
                link: u32_at(b, h + 0x28)? as usize,
                entsize: u64_at(b, h + 0x38)? as usize,
            }
        } else {
            Section {
                kind: u32_at(b, h + 4)?,
                offset: u32_at(b, h + 0x10)? as usize,
                size: u32_at(b, h + 0x14)? as usize,
                link: u32_at(b, h + 0x18)? as usize,
                entsize: u32_at(b, h + 0x24)? as usize,
            }
        });
    }
    const SHT_DYNSYM: u32 = 11;
    const SHT_GNU_VERNEED: u32 = 0x6fff_fffe;
    let strings = |s: &Section| sections.get(s.link).map(|t| t.offset);
    let mut exports = BTreeSet::new();
    let mut glibc: Option<(u32, u32)> = None;
    for s in &sections {
        if s.kind == SHT_DYNSYM && s.entsize > 0 {
            let names = strings(s).ok_or("a dynamic symbol table without strings")?;
            for k in 0..s.size / s.entsize {
                let e = s.offset + k * s.entsize;
                let (name, info, shndx) = if wide {
                    (
                        u32_at(b, e)?,
                        *b.get(e + 4).ok_or("truncated symbol")?,
                        u16_at(b, e + 6)?,
                    )
                } else {
                    (
                        u32_at(b, e)?,
                        *b.get(e + 12).ok_or("truncated symbol")?,
                        u16_at(b, e + 14)?,
                    )
                };
                let (bind, kind) = (info >> 4, info & 0xf);
                // Defined (not UND), global or weak, a function.
                if shndx != 0 && (bind == 1 || bind == 2) && kind == 2 {
                    exports.insert(c_str(b, names + name as usize)?);
                }
            }
        }
        if s.kind == SHT_GNU_VERNEED {
            let names = strings(s).ok_or("a version table without strings")?;
            let mut need = s.offset;
            loop {
                let (count, aux, next) = (
                    u16_at(b, need + 2)?,
                    u32_at(b, need + 8)?,
                    u32_at(b, need + 12)?,
                );
                let mut a = need + aux as usize;
                for _ in 0..count {
                    let name = c_str(b, names + u32_at(b, a + 8)? as usize)?;
                    if let Some(v) = name.strip_prefix("GLIBC_") {
                        let mut parts = v.split('.').map(|p| p.parse::<u32>().unwrap_or(0));
                        let version = (parts.next().unwrap_or(0), parts.next().unwrap_or(0));
                        glibc = glibc.max(Some(version));
                    }
                    let step = u32_at(b, a + 12)? as usize;
                    if step == 0 {
                        break;
                    }
                    a += step;
                }
                if next == 0 {
                    break;
                }
                need += next as usize;
            }
        }
    }
    Ok(Library {
        format: "ELF",
        arch,
        exports,
        glibc,
    })
}

fn pe(b: &[u8]) -> Result<Library, String> {
    let pe = u32_at(b, 0x3c)? as usize;
    if b.get(pe..pe + 4) != Some(b"PE\0\0") {
        return Err("an MZ file without a PE header".into());
    }
    let coff = pe + 4;
    let arch = match u16_at(b, coff)? {
        0x8664 => "x86_64".to_string(),
        0x14c => "x86".to_string(),
        0xaa64 => "aarch64".to_string(),
        m => format!("PE machine 0x{m:x}"),
    };
    let nsections = u16_at(b, coff + 2)? as usize;
    let optional = coff + 20;
    let optional_size = u16_at(b, coff + 16)? as usize;
    let (count_at, dirs_at) = match u16_at(b, optional)? {
        0x20b => (optional + 108, optional + 112),
        0x10b => (optional + 92, optional + 96),
        m => return Err(format!("PE optional header of unknown kind 0x{m:x}")),
    };
    let mut exports = BTreeSet::new();
    if u32_at(b, count_at)? > 0 {
        let export_rva = u32_at(b, dirs_at)? as usize;
        let table = optional + optional_size;
        // RVA → file offset through the section table.
        let offset = |rva: usize| -> Result<usize, String> {
            for k in 0..nsections {
                let h = table + 40 * k;
                let (size, va, raw) = (
                    u32_at(b, h + 8)? as usize,
                    u32_at(b, h + 12)? as usize,
                    u32_at(b, h + 20)? as usize,
                );
                let raw_size = u32_at(b, h + 16)? as usize;
                if rva >= va && rva < va + size.max(raw_size) {
                    return Ok(raw + rva - va);
                }
            }
            Err(format!("address 0x{rva:x} is in no section"))
        };
        if export_rva != 0 {
            let dir = offset(export_rva)?;
            let names = u32_at(b, dir + 24)? as usize;
            let table = offset(u32_at(b, dir + 32)? as usize)?;
            for k in 0..names {
                let name = offset(u32_at(b, table + 4 * k)? as usize)?;
                exports.insert(c_str(b, name)?);
            }
        }
    }
    Ok(Library {
        format: "PE",
        arch,
        exports,
        glibc: None,
    })
}

fn macho(b: &[u8]) -> Result<Library, String> {
    let arch = match u32_at(b, 4)? {
        0x0100_0007 => "x86_64".to_string(),
        0x0100_000c => "aarch64".to_string(),
        c => format!("Mach-O CPU type 0x{c:x}"),
    };
    let ncmds = u32_at(b, 16)? as usize;
    let mut at = 32;
    let mut exports = BTreeSet::new();
    const LC_SYMTAB: u32 = 0x2;
    for _ in 0..ncmds {
        let (cmd, size) = (u32_at(b, at)?, u32_at(b, at + 4)? as usize);
        if cmd == LC_SYMTAB {
            let (symoff, nsyms, stroff) = (
                u32_at(b, at + 8)? as usize,
                u32_at(b, at + 12)? as usize,
                u32_at(b, at + 16)? as usize,
            );
            for k in 0..nsyms {
                let e = symoff + 16 * k;
                let kind = *b.get(e + 4).ok_or("truncated symbol")?;
                // External (N_EXT) and defined in a section (N_SECT).
                if kind & 0x01 != 0 && kind & 0x0e == 0x0e {
                    let name = c_str(b, stroff + u32_at(b, e)? as usize)?;
                    exports.insert(name.strip_prefix('_').unwrap_or(&name).to_string());
                }
            }
        }
        if size == 0 {
            break;
        }
        at += size;
    }
    Ok(Library {
        format: "Mach-O",
        arch,
        exports,
        glibc: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_host_binary_itself_reads_as_an_x86_64_elf_with_glibc_needs() {
        let me = std::fs::read(std::env::current_exe().unwrap()).unwrap();
        let lib = read(&me).unwrap();
        assert_eq!((lib.format, lib.arch.as_str()), ("ELF", "x86_64"));
        assert!(lib.glibc.is_some_and(|v| v >= (2, 2)), "{:?}", lib.glibc);
    }

    #[test]
    fn other_files_are_refused_with_a_reason() {
        assert!(read(b"hello world")
            .unwrap_err()
            .contains("not a shared library"));
        assert!(read(&[0xca, 0xfe, 0xba, 0xbe, 0, 0])
            .unwrap_err()
            .contains("universal"));
        assert!(read(b"MZ\0\0").is_err());
    }
}

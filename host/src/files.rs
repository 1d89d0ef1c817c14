//! Opening and writing files physrc does not trust (see docs/user-guide.md,
//! "Security"): FMU archives, scenario and data files, and every
//! file of an output folder.
//!
//! - Inputs are opened only when they are regular files: a FIFO is refused
//!   at once (it is opened non-blocking and checked before any read), and a
//!   device such as `/dev/zero` is refused before it is read; reads stop at
//!   a limit, which the error names.
//! - Output files are never written through a symbolic link and never
//!   replace anything but a regular file: a whole file is written to a
//!   temporary file in its own folder, synced, and renamed over the old one,
//!   so a reader (or a full disk) never leaves half a file in its place.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// The largest scenario file read.
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;
/// The largest data file (CSV table) read.
pub const MAX_DATA_BYTES: u64 = 1 << 30;

fn invalid(reason: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidInput, reason)
}

/// What a non-regular file is, for an error message.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_symlink() {
        "a symbolic link"
    } else if t.is_dir() {
        "a folder"
    } else {
        "not a regular file"
    }
}

/// Refuse anything but a regular file (links followed): a plugin library
/// is checked this way before `dlopen`, which would block on a FIFO.
pub fn check_regular(path: &Path) -> std::io::Result<()> {
    let meta = std::fs::metadata(path)?;
    if meta.is_file() {
        Ok(())
    } else {
        Err(invalid(format!(
            "{} is {}, not a regular file",
            path.display(),
            kind_of(&meta)
        )))
    }
}

/// Open `path` for reading if it is a regular file. Opened non-blocking,
/// so a FIFO without a writer cannot hang the open; the check then runs on
/// the opened file, so the file read is the file checked.
pub fn open_regular(path: &Path) -> std::io::Result<File> {
    let mut options = OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(invalid(format!(
            "{} is {}, not a regular file",
            path.display(),
            kind_of(&meta)
        )));
    }
    #[cfg(unix)]
    set_blocking(&file)?;
    Ok(file)
}

#[cfg(unix)]
fn set_blocking(file: &File) -> std::io::Result<()> {
    use std::os::unix::io::AsRawFd;
    let fd = file.as_raw_fd();
    // SAFETY: fcntl on a descriptor this function's caller owns, integer flags only.
    let flags = unsafe { libc::fcntl(fd, libc::F_GETFL) };
    if flags < 0 || unsafe { libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK) } < 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

/// A byte count for messages: `1 GiB`, `64 MiB`, else bytes.
pub fn bytes_text(n: u64) -> String {
    const MIB: u64 = 1 << 20;
    if n >= 1 << 30 && n & ((1 << 30) - 1) == 0 {
        format!("{} GiB", n >> 30)
    } else if n >= MIB && n & (MIB - 1) == 0 {
        format!("{} MiB", n / MIB)
    } else {
        format!("{n} bytes")
    }
}

/// Read at most `limit` bytes from `reader`; more is an error naming the limit.
pub fn read_capped(reader: impl Read, limit: u64, what: &str) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    reader
        .take(limit.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(invalid(format!(
            "{what} is larger than the limit of {}",
            bytes_text(limit)
        )));
    }
    Ok(bytes)
}

/// The bytes of the regular file `path`, refused above `limit` bytes.
pub fn read_regular(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let file = open_regular(path)?;
    let len = file.metadata()?.len();
    if len > limit {
        return Err(invalid(format!(
            "{} is {len} bytes, larger than the limit of {}",
            path.display(),
            bytes_text(limit)
        )));
    }
    read_capped(file, limit, &path.display().to_string())
}

/// [`read_regular`] as UTF-8 text.
pub fn read_regular_text(path: &Path, limit: u64) -> std::io::Result<String> {
    String::from_utf8(read_regular(path, limit)?).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{} is not UTF-8 text", path.display()),
        )
    })
}

/// Refuse to replace or follow what is at `path` unless it is a regular
/// file or nothing.
pub fn check_replaceable(path: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) if meta.is_file() => Ok(()),
        Ok(meta) => Err(invalid(format!(
            "{} is {}; physrc does not follow links here and uses only regular files",
            path.display(),
            kind_of(&meta)
        ))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

/// A fresh temporary name beside `path`, unique within this process too
/// (threads of one run write different files at once).
pub fn temp_beside(path: &Path, tag: &str) -> std::path::PathBuf {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map_or("file".into(), |n| n.to_string_lossy());
    path.with_file_name(format!(
        ".{name}.{tag}-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ))
}

/// Create a new file exclusively, never through a link.
pub fn create_new(path: &Path) -> std::io::Result<File> {
    let mut options = OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NOFOLLOW);
    }
    options.open(path)
}

/// Write `path` whole: to a temporary file beside it, synced, then renamed
/// over it, so the old file stays until the new one is complete. Only a
/// regular file (or nothing) is replaced; the temporary file is removed on
/// failure. Errors name the file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_with(path, |file| file.write_all(bytes))
}

/// [`write_atomic`] with the content written by `fill`.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut File) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let named = |e: std::io::Error| {
        std::io::Error::new(e.kind(), format!("cannot write {}: {e}", path.display()))
    };
    check_replaceable(path)?;
    let temp = temp_beside(path, "partial");
    let result = (|| {
        let mut file = create_new(&temp)?;
        fill(&mut file)?;
        file.sync_all()?;
        drop(file);
        // Checked again right before the rename: it replaces a link
        // itself rather than its target, but a link there is refused all the same.
        check_replaceable(path)?;
        std::fs::rename(&temp, path)?;
        sync_parent(path);
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    result.map_err(named)
}

/// Make a rename durable. Best effort: not every file system syncs folders.
pub fn sync_parent(path: &Path) {
    if let Some(parent) = path.parent() {
        let parent = if parent.as_os_str().is_empty() {
            Path::new(".")
        } else {
            parent
        };
        if let Ok(dir) = File::open(parent) {
            let _ = dir.sync_all();
        }
    }
}

/// Open `path` for reading and writing (created if `create`), never
/// through a link, refusing anything but a regular file and never blocking
/// on a FIFO.
pub fn open_rw(path: &Path, create: bool, append: bool) -> std::io::Result<File> {
    let mut options = OpenOptions::new();
    options.read(true).create(create);
    if append {
        options.append(true);
    } else {
        options.write(true);
    }
    open_no_link(options, path, "; physrc writes only regular files")
}

/// The bytes of `path` inside an output folder: like [`read_regular`] but
/// never through a link (a planted link would show another file's content).
pub fn read_own(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let mut options = OpenOptions::new();
    options.read(true);
    let file = open_no_link(options, path, ", not a regular file")?;
    read_capped(file, limit, &path.display().to_string())
}

/// Opens `path` with `options`, never through a link and without blocking
/// on a FIFO, and keeps it only if it is a regular file (`refusal` ends the
/// error that names what it is instead). Blocking is restored after the
/// check, so reads and writes behave as usual.
fn open_no_link(mut options: OpenOptions, path: &Path, refusal: &str) -> std::io::Result<File> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(|e| {
        if let Err(refused) = check_replaceable(path) {
            refused
        } else {
            e
        }
    })?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(invalid(format!(
            "{} is {}{refusal}",
            path.display(),
            kind_of(&meta)
        )));
    }
    #[cfg(unix)]
    set_blocking(&file)?;
    Ok(file)
}

/// Whether process `pid` still runs (temporary files named by a pid are
/// removed only when their writer is gone).
#[cfg(unix)]
pub fn process_alive(pid: u32) -> bool {
    let Ok(pid) = i32::try_from(pid) else {
        return false;
    };
    // SAFETY: signal 0 only asks whether the process exists.
    let rc = unsafe { libc::kill(pid, 0) };
    rc == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}

#[cfg(not(unix))]
pub fn process_alive(_pid: u32) -> bool {
    true
}

/// [`read_own`] as UTF-8 text, without a limit (physrc's own logs).
pub fn read_own_text(path: &Path) -> std::io::Result<String> {
    String::from_utf8(read_own(path, u64::MAX)?).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{} is not UTF-8 text", path.display()),
        )
    })
}

/// Create the folder `path` if missing; refuse a link or a non-folder there.
pub fn ensure_dir(path: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(meta) => Err(invalid(format!(
            "{} is {}, not a folder; physrc does not follow links in output folders",
            path.display(),
            kind_of(&meta)
        ))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => match std::fs::create_dir(path) {
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => ensure_dir(path),
            other => other,
        },
        Err(e) => Err(e),
    }
}

/// Append `line` (one whole line, newline included) to the log `file`, or
/// nothing: a write cut short (a full disk) is undone by cutting the file
/// back to its length before, so no partial line is ever left for the next
/// line to be glued onto. The caller holds the folder lock, so no other
/// process appends meanwhile.
pub fn append_line(file: &mut File, line: &[u8]) -> std::io::Result<()> {
    debug_assert!(line.ends_with(b"\n"));
    let before = file.metadata()?.len();
    let written = file.write_all(line).and_then(|()| file.sync_data());
    if let Err(e) = written {
        let undone = file.set_len(before).and_then(|()| file.sync_data());
        return Err(match undone {
            Ok(()) => e,
            Err(u) => std::io::Error::new(
                e.kind(),
                format!("{e}; cutting back the partial line also failed: {u}"),
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("physrc-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_and_a_device_are_refused_at_once_and_reads_stop_at_the_limit() {
        let dir = scratch("fifo");
        let fifo = dir.join("fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let started = std::time::Instant::now();
        let e = read_regular(&fifo, 1 << 20).unwrap_err().to_string();
        assert!(e.contains("a FIFO, not a regular file"), "{e}");
        assert!(started.elapsed() < std::time::Duration::from_secs(2));
        let e = check_regular(&fifo).unwrap_err().to_string();
        assert!(e.contains("a FIFO"), "{e}");
        let e = read_regular(Path::new("/dev/zero"), 1 << 20)
            .unwrap_err()
            .to_string();
        assert!(e.contains("/dev/zero is a device"), "{e}");
        let big = dir.join("big");
        std::fs::write(&big, vec![b'x'; 2000]).unwrap();
        let e = read_regular(&big, 1000).unwrap_err().to_string();
        assert!(e.contains("larger than the limit of 1000 bytes"), "{e}");
        assert_eq!(read_regular(&big, 2000).unwrap().len(), 2000);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(unix)]
    #[test]
    fn atomic_writes_refuse_links_and_devices_and_leave_no_temporary_file() {
        let dir = scratch("atomic");
        let victim = dir.join("victim");
        std::fs::write(&victim, "keep").unwrap();
        let link = dir.join("summary.csv");
        std::os::unix::fs::symlink(&victim, &link).unwrap();
        let e = write_atomic(&link, b"new").unwrap_err().to_string();
        assert!(e.contains("a symbolic link"), "{e}");
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
        let e = write_atomic(Path::new("/dev/null"), b"x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("a device"), "{e}");
        let e = open_rw(&link, true, false).unwrap_err().to_string();
        assert!(e.contains("a symbolic link"), "{e}");
        let good = dir.join("good.csv");
        write_atomic(&good, b"one").unwrap();
        write_atomic(&good, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&good).unwrap(), "two");
        let failed = write_atomic_with(&good, |f| {
            f.write_all(b"half")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(failed.unwrap_err().to_string().contains("disk full"));
        assert_eq!(std::fs::read_to_string(&good).unwrap(), "two");
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 3, "no temporary file left: {names:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

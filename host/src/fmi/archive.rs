//! The FMU archive on disk: read its model description and unpack it once
//! into a cache folder named by the archive's content hash, so every process
//! (sweep workers included) loads the same files and nothing is unpacked twice.
//!
//! An FMU archive is untrusted input (docs/user-guide.md, "Security"), and the cache
//! holds the code physrc will load, so:
//! - the cache is private to the user: `PHYSRC_FMU_CACHE`, else
//!   `$XDG_CACHE_HOME/physrc/fmu` or `~/.cache/physrc/fmu`, else
//!   `<tmp>/physrc-fmu-cache-<uid>`; it must be a real folder owned by the
//!   user that no one else can write (created `0700`), or it is refused;
//! - an existing entry is used only when every file matches the size and
//!   CRC-32 the archive records for it; a damaged entry is unpacked anew;
//! - entries are unpacked by hand: no symbolic links, no names leaving the
//!   folder, and limits on the archive, its unpacked bytes and its model
//!   description, each named when refused;
//! - a failed unpack removes its partial folder, and partial folders of
//!   processes that died are removed by the next unpack.

use crate::files;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest FMU archive read.
pub const MAX_ARCHIVE_BYTES: u64 = 1 << 30;
/// The most bytes an FMU may unpack to, all files together.
pub const MAX_UNPACKED_BYTES: u64 = 1 << 30;
/// The largest `modelDescription.xml` read.
pub const MAX_XML_BYTES: u64 = 64 << 20;
/// The most files an archive may hold.
pub const MAX_ENTRIES: usize = 100_000;

/// The cache root, created private if missing and checked to be private
/// (see the module comment for where it is).
pub fn cache_root() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("PHYSRC_FMU_CACHE") {
        let root = PathBuf::from(p);
        prepare_root(&root).map_err(|e| format!("{e} (PHYSRC_FMU_CACHE)"))?;
        return Ok(root);
    }
    let home = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| {
            std::env::var_os("HOME")
                .map(|h| PathBuf::from(h).join(".cache"))
                .filter(|p| p.is_absolute())
        })
        .map(|c| c.join("physrc").join("fmu"));
    if let Some(root) = home {
        // A home folder that cannot be written (some CI runners) falls back
        // to the temporary folder; one that is not private is an error.
        match prepare_root(&root) {
            Ok(()) => return Ok(root),
            Err(e) if root.exists() => return Err(e),
            Err(_) => {}
        }
    }
    let root = std::env::temp_dir().join(format!("physrc-fmu-cache-{}", user_id()));
    prepare_root(&root)?;
    Ok(root)
}

#[cfg(unix)]
fn user_id() -> u32 {
    // SAFETY: geteuid takes no arguments and cannot fail.
    unsafe { libc::geteuid() }
}

#[cfg(not(unix))]
fn user_id() -> u32 {
    0
}

/// Create `root` (mode 0700) if missing; refuse it unless it is a real
/// folder of this user that no other user can write.
fn prepare_root(root: &Path) -> Result<(), String> {
    if std::fs::symlink_metadata(root).is_err() {
        let mut builder = std::fs::DirBuilder::new();
        builder.recursive(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::DirBuilderExt;
            builder.mode(0o700);
        }
        builder
            .create(root)
            .map_err(|e| format!("cannot create the FMU cache folder {}: {e}", root.display()))?;
    }
    check_private(root)
}

#[cfg(unix)]
fn check_private(root: &Path) -> Result<(), String> {
    use std::os::unix::fs::MetadataExt;
    let meta = std::fs::symlink_metadata(root)
        .map_err(|e| format!("cannot read the FMU cache folder {}: {e}", root.display()))?;
    let refuse = |why: String| {
        format!(
            "the FMU cache folder {} {why}; physrc loads code from it, so it must be a \
             folder of your own that no one else can write (remove it, or set \
             PHYSRC_FMU_CACHE to another folder)",
            root.display()
        )
    };
    if !meta.file_type().is_dir() {
        return Err(refuse("is not a folder (a link or a file)".into()));
    }
    if meta.uid() != user_id() {
        return Err(refuse(format!(
            "is owned by uid {}, not by you (uid {})",
            meta.uid(),
            user_id()
        )));
    }
    if meta.mode() & 0o022 != 0 {
        return Err(refuse(format!(
            "can be written by others (mode {:o})",
            meta.mode() & 0o777
        )));
    }
    Ok(())
}

#[cfg(not(unix))]
fn check_private(root: &Path) -> Result<(), String> {
    if std::fs::symlink_metadata(root).is_ok_and(|m| m.is_dir()) {
        Ok(())
    } else {
        Err(format!(
            "the FMU cache folder {} is not a folder",
            root.display()
        ))
    }
}

/// 64-bit FNV-1a of the bytes, from `seed` (the standard offset basis is 0xcbf29ce484222325).
pub fn fnv64(bytes: &[u8], seed: u64) -> u64 {
    let mut h = seed;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The cache key of an archive: its FNV-1a hash and length.
fn content_hash(bytes: &[u8]) -> String {
    format!(
        "{:016x}-{:x}",
        fnv64(bytes, 0xcbf2_9ce4_8422_2325),
        bytes.len()
    )
}

/// An FMU unpacked in the cache.
pub struct Unpacked {
    pub dir: PathBuf,
    pub model_description: String,
}

/// One file or folder of the archive, as its central directory records it.
struct Entry {
    index: usize,
    path: PathBuf,
    dir: bool,
    size: u64,
    crc: u32,
    executable: bool,
}

/// The archive's entries, refused if one is a link or leaves the folder,
/// or if together they unpack to more than [`MAX_UNPACKED_BYTES`].
fn entries(
    zip: &mut zip::ZipArchive<std::io::Cursor<&[u8]>>,
    limit: u64,
) -> Result<Vec<Entry>, String> {
    if zip.len() > MAX_ENTRIES {
        return Err(format!(
            "the archive holds {} files, more than the limit of {MAX_ENTRIES}",
            zip.len()
        ));
    }
    let mut out = Vec::with_capacity(zip.len());
    let mut total: u64 = 0;
    for index in 0..zip.len() {
        let file = zip
            .by_index_raw(index)
            .map_err(|e| format!("entry {index} of the archive is unreadable: {e}"))?;
        let name = String::from_utf8_lossy(file.name_raw()).into_owned();
        let path = file
            .enclosed_name()
            .ok_or_else(|| format!("entry '{name}': the name leaves the FMU's folder"))?;
        if file.is_symlink() {
            return Err(format!(
                "entry '{name}' is a symbolic link; physrc unpacks only files and folders"
            ));
        }
        total = total
            .checked_add(file.size())
            .filter(|t| *t <= limit)
            .ok_or_else(|| {
                format!(
                    "the archive unpacks to more than the limit of {} (at entry '{name}')",
                    files::bytes_text(limit)
                )
            })?;
        out.push(Entry {
            index,
            path,
            dir: file.is_dir(),
            size: file.size(),
            crc: file.crc32(),
            executable: file.unix_mode().is_some_and(|m| m & 0o111 != 0),
        });
    }
    Ok(out)
}

/// Read `path`, check it is a zip with a model description, and unpack it
/// into the cache unless an earlier call already did (and its files are intact).
pub fn unpack(path: &Path) -> Result<Unpacked, String> {
    let bytes = files::read_regular(path, MAX_ARCHIVE_BYTES)
        .map_err(|e| format!("cannot read the file: {e}"))?;
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(&bytes[..]))
        .map_err(|e| format!("not a zip archive ({e})"))?;
    let entries = entries(&mut zip, MAX_UNPACKED_BYTES)?;
    let model_description = {
        let file = zip
            .by_name("modelDescription.xml")
            .map_err(|_| "the archive has no modelDescription.xml".to_string())?;
        if file.size() > MAX_XML_BYTES {
            return Err(format!(
                "modelDescription.xml is {} bytes, more than the limit of {}",
                file.size(),
                files::bytes_text(MAX_XML_BYTES)
            ));
        }
        let xml = files::read_capped(file, MAX_XML_BYTES, "modelDescription.xml")
            .map_err(|e| format!("cannot read modelDescription.xml: {e}"))?;
        String::from_utf8(xml).map_err(|_| "modelDescription.xml is not UTF-8".to_string())?
    };
    let root = cache_root()?;
    remove_stale_partials(&root);
    let dir = root.join(content_hash(&bytes));
    if std::fs::symlink_metadata(&dir).is_ok() {
        match verify(&dir, &entries) {
            Ok(()) => {
                return Ok(Unpacked {
                    dir,
                    model_description,
                })
            }
            Err(why) => {
                crate::say!(
                    "note: the cached copy of {} is damaged ({why}); unpacking it again",
                    path.display()
                );
                discard(&root, &dir)?;
            }
        }
    }
    // Unpack beside the final folder and rename, so a concurrent process
    // never sees a half-written FMU.
    let partial = root.join(format!(
        "{}.partial-{}",
        content_hash(&bytes),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&partial);
    let unpacked = extract(&mut zip, &entries, &partial);
    if let Err(e) = unpacked {
        let _ = std::fs::remove_dir_all(&partial);
        return Err(e);
    }
    if std::fs::rename(&partial, &dir).is_err() {
        // Another process won the race; its copy is checked like any other.
        let _ = std::fs::remove_dir_all(&partial);
        verify(&dir, &entries).map_err(|why| {
            format!(
                "the FMU cache entry {} is damaged ({why}) while another process unpacks it",
                dir.display()
            )
        })?;
    }
    Ok(Unpacked {
        dir,
        model_description,
    })
}

/// Move a damaged entry aside (a rename is atomic, so no process loads half
/// of it) and remove it.
fn discard(root: &Path, dir: &Path) -> Result<(), String> {
    let aside = root.join(format!(
        "{}.partial-{}",
        dir.file_name()
            .map_or("entry".into(), |n| n.to_string_lossy()),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&aside);
    std::fs::rename(dir, &aside).map_err(|e| {
        format!(
            "cannot remove the damaged cache entry {}: {e}",
            dir.display()
        )
    })?;
    let _ = std::fs::remove_dir_all(&aside);
    Ok(())
}

/// Check that `dir` holds every entry: folders as folders, files as
/// regular files (no links) of the recorded size and CRC-32.
fn verify(dir: &Path, entries: &[Entry]) -> Result<(), String> {
    let meta = std::fs::symlink_metadata(dir).map_err(|e| e.to_string())?;
    if !meta.file_type().is_dir() {
        return Err("it is not a folder".into());
    }
    for e in entries {
        let file = dir.join(&e.path);
        let shown = e.path.display();
        let meta = std::fs::symlink_metadata(&file).map_err(|_| format!("{shown} is missing"))?;
        if e.dir {
            if !meta.file_type().is_dir() {
                return Err(format!("{shown} is not a folder"));
            }
            continue;
        }
        if !meta.file_type().is_file() {
            return Err(format!("{shown} is not a regular file"));
        }
        if meta.len() != e.size {
            return Err(format!(
                "{shown} is {} bytes, the archive's is {}",
                meta.len(),
                e.size
            ));
        }
        let mut hasher = crc32fast::Hasher::new();
        let mut reader = std::fs::File::open(&file).map_err(|e| format!("{shown}: {e}"))?;
        let mut buffer = vec![0u8; 1 << 16];
        loop {
            let n = reader
                .read(&mut buffer)
                .map_err(|e| format!("{shown}: {e}"))?;
            if n == 0 {
                break;
            }
            hasher.update(&buffer[..n]);
        }
        if hasher.finalize() != e.crc {
            return Err(format!("{shown} differs from the archive's"));
        }
    }
    Ok(())
}

/// Unpack every entry into the new folder `into`, checking each file's
/// size and CRC-32 as it is written.
fn extract(
    zip: &mut zip::ZipArchive<std::io::Cursor<&[u8]>>,
    entries: &[Entry],
    into: &Path,
) -> Result<(), String> {
    let mut builder = std::fs::DirBuilder::new();
    builder.recursive(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::DirBuilderExt;
        builder.mode(0o700);
    }
    let mkdir = |dir: &Path| {
        builder
            .create(dir)
            .map_err(|e| format!("cannot create the cache folder {}: {e}", dir.display()))
    };
    mkdir(into)?;
    for e in entries {
        let target = into.join(&e.path);
        if e.dir {
            mkdir(&target)?;
            continue;
        }
        if let Some(parent) = target.parent() {
            mkdir(parent)?;
        }
        let shown = e.path.display();
        let mut options = std::fs::OpenOptions::new();
        options.write(true).create_new(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            options
                .mode(if e.executable { 0o700 } else { 0o600 })
                .custom_flags(libc::O_NOFOLLOW);
        }
        let mut out = options
            .open(&target)
            .map_err(|err| format!("cannot unpack {shown} into {}: {err}", into.display()))?;
        let file = zip
            .by_index(e.index)
            .map_err(|err| format!("entry '{shown}' is unreadable: {err}"))?;
        // The recorded size can lie; never write more than it says.
        let mut hasher = crc32fast::Hasher::new();
        let mut reader = file.take(e.size.saturating_add(1));
        let mut buffer = vec![0u8; 1 << 16];
        let mut written: u64 = 0;
        loop {
            let n = reader
                .read(&mut buffer)
                .map_err(|err| format!("entry '{shown}' is unreadable: {err}"))?;
            if n == 0 {
                break;
            }
            written += n as u64;
            if written > e.size {
                return Err(format!(
                    "entry '{shown}' holds more bytes than the archive records ({})",
                    e.size
                ));
            }
            hasher.update(&buffer[..n]);
            std::io::Write::write_all(&mut out, &buffer[..n])
                .map_err(|err| format!("cannot unpack {shown} into {}: {err}", into.display()))?;
        }
        if written != e.size || hasher.finalize() != e.crc {
            return Err(format!(
                "entry '{shown}' does not match its recorded size and CRC-32"
            ));
        }
    }
    Ok(())
}

/// Remove `<key>.partial-<pid>` folders of processes no longer running
/// (killed while unpacking).
fn remove_stale_partials(root: &Path) {
    let Ok(list) = std::fs::read_dir(root) else {
        return;
    };
    for entry in list.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.rsplit_once(".partial-"))
            .and_then(|(_, pid)| pid.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !files::process_alive(pid) {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// The cache is per process environment; the tests share one lock so
    /// each sees its own `PHYSRC_FMU_CACHE`.
    static ENV: std::sync::Mutex<()> = std::sync::Mutex::new(());

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("physrc-archive-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn fmu(path: &Path, entries: &[(&str, &[u8])]) {
        let mut zip = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
        // Stored, so a test can damage an entry's bytes in place.
        let stored = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        for (name, bytes) in entries {
            zip.start_file(*name, stored).unwrap();
            zip.write_all(bytes).unwrap();
        }
        zip.finish().unwrap();
    }

    const XML: &[u8] = b"<fmiModelDescription/>";

    fn with_cache<T>(cache: &Path, f: impl FnOnce() -> T) -> T {
        let _guard = ENV.lock().unwrap_or_else(|e| e.into_inner());
        std::env::set_var("PHYSRC_FMU_CACHE", cache);
        let out = f();
        std::env::remove_var("PHYSRC_FMU_CACHE");
        out
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut n: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        n.sort();
        n
    }

    #[cfg(unix)]
    #[test]
    fn a_planted_cache_entry_is_replaced_by_the_archives_own_files() {
        use std::os::unix::fs::PermissionsExt;
        let dir = scratch("planted");
        let archive = dir.join("m.fmu");
        fmu(
            &archive,
            &[
                ("modelDescription.xml", XML),
                ("binaries/x86_64-linux/m.so", b"the real binary"),
            ],
        );
        let cache = dir.join("cache");
        std::fs::create_dir(&cache).unwrap();
        std::fs::set_permissions(&cache, std::fs::Permissions::from_mode(0o700)).unwrap();
        // Someone who can predict the key plants an entry with their own binary.
        let key = content_hash(&std::fs::read(&archive).unwrap());
        let planted = cache.join(&key).join("binaries/x86_64-linux");
        std::fs::create_dir_all(&planted).unwrap();
        std::fs::write(cache.join(&key).join("modelDescription.xml"), XML).unwrap();
        std::fs::write(planted.join("m.so"), b"planted code").unwrap();
        let unpacked = with_cache(&cache, || unpack(&archive)).unwrap();
        let so = unpacked.dir.join("binaries/x86_64-linux/m.so");
        assert_eq!(std::fs::read(&so).unwrap(), b"the real binary");
        // Damage is repaired the same way: a truncated or deleted binary.
        std::fs::write(&so, b"the real").unwrap();
        with_cache(&cache, || unpack(&archive)).unwrap();
        assert_eq!(std::fs::read(&so).unwrap(), b"the real binary");
        std::fs::remove_file(&so).unwrap();
        with_cache(&cache, || unpack(&archive)).unwrap();
        assert_eq!(std::fs::read(&so).unwrap(), b"the real binary");
        assert_eq!(names(&cache), [key], "no partial folder left");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(unix)]
    #[test]
    fn a_cache_others_can_write_or_a_link_is_refused() {
        use std::os::unix::fs::PermissionsExt;
        let dir = scratch("shared");
        let archive = dir.join("m.fmu");
        fmu(&archive, &[("modelDescription.xml", XML)]);
        let cache = dir.join("cache");
        std::fs::create_dir(&cache).unwrap();
        std::fs::set_permissions(&cache, std::fs::Permissions::from_mode(0o777)).unwrap();
        let e = with_cache(&cache, || unpack(&archive)).err().unwrap();
        assert!(e.contains("can be written by others (mode 777)"), "{e}");
        let link = dir.join("link");
        std::os::unix::fs::symlink(&cache, &link).unwrap();
        let e = with_cache(&link, || unpack(&archive)).err().unwrap();
        assert!(e.contains("is not a folder (a link or a file)"), "{e}");
        // A root physrc creates itself is private.
        let fresh = dir.join("fresh/cache");
        with_cache(&fresh, || unpack(&archive)).unwrap();
        let mode = std::fs::metadata(&fresh).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o700);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_failed_unpack_leaves_no_partial_folder() {
        let dir = scratch("failed");
        let archive = dir.join("m.fmu");
        fmu(
            &archive,
            &[
                ("modelDescription.xml", XML),
                ("binaries/x86_64-linux/m.so", b"binary"),
                ("resources/a", b"one"),
            ],
        );
        // Corrupt the stored bytes of the last entry: its CRC-32 no longer matches.
        let mut bytes = std::fs::read(&archive).unwrap();
        let at = bytes.windows(3).rposition(|w| w == b"one").unwrap();
        bytes[at] = b'X';
        std::fs::write(&archive, &bytes).unwrap();
        let cache = dir.join("cache");
        let e = with_cache(&cache, || unpack(&archive)).err().unwrap();
        assert!(e.contains("resources/a"), "{e}");
        assert!(names(&cache).is_empty(), "left: {:?}", names(&cache));
        // A partial folder of a process that died is removed by the next unpack.
        std::fs::create_dir_all(cache.join("abc.partial-999999999")).unwrap();
        fmu(&archive, &[("modelDescription.xml", XML)]);
        with_cache(&cache, || unpack(&archive)).unwrap();
        assert_eq!(names(&cache).len(), 1, "{:?}", names(&cache));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn links_and_oversized_descriptions_are_refused_naming_the_limit() {
        let dir = scratch("limits");
        let cache = dir.join("cache");
        let archive = dir.join("m.fmu");
        let mut zip = zip::ZipWriter::new(std::fs::File::create(&archive).unwrap());
        zip.start_file(
            "modelDescription.xml",
            zip::write::SimpleFileOptions::default(),
        )
        .unwrap();
        zip.write_all(XML).unwrap();
        zip.add_symlink(
            "binaries/x86_64-linux/m.so",
            "/tmp/x.so",
            zip::write::SimpleFileOptions::default(),
        )
        .unwrap();
        zip.finish().unwrap();
        let e = with_cache(&cache, || unpack(&archive)).err().unwrap();
        assert!(e.contains("is a symbolic link"), "{e}");
        // The unpacked total is checked on the sizes the archive records,
        // before anything is written (here at a limit a test can reach).
        let bomb = vec![0u8; 3 << 20];
        fmu(
            &archive,
            &[("modelDescription.xml", XML), ("a", &bomb), ("b", &bomb)],
        );
        let bytes = std::fs::read(&archive).unwrap();
        let mut zip = zip::ZipArchive::new(std::io::Cursor::new(&bytes[..])).unwrap();
        let e = entries(&mut zip, 5 << 20).err().unwrap();
        assert!(
            e.contains("more than the limit of 5 MiB (at entry 'b')"),
            "{e}"
        );
        assert!(entries(&mut zip, 7 << 20).is_ok());
        let big = vec![b' '; (MAX_XML_BYTES + 1) as usize];
        fmu(&archive, &[("modelDescription.xml", &big)]);
        let e = with_cache(&cache, || unpack(&archive)).err().unwrap();
        assert!(e.contains("more than the limit of 64 MiB"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! The exclusive lock on an output folder: one process at a time runs,
//! merges or reports into a folder, so a trial log never mixes two runs.
//!
//! The lock is an advisory `flock` on `<folder>/.physrc.lock`, held for the
//! life of a [`FolderLock`]. The kernel drops it when its holder dies, so a
//! lock left by a killed process is simply taken over; the file's text
//! (the holder's pid and command line) is only there to name the holder to
//! whoever is refused. The file is emptied, never deleted, on release:
//! deleting it would let two later processes lock two different files.

use anyhow::{bail, Context};
use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

pub const LOCK: &str = ".physrc.lock";

/// A held lock; released when dropped.
#[derive(Debug)]
pub struct FolderLock {
    file: File,
    path: PathBuf,
}

impl FolderLock {
    /// Lock the existing folder `dir` for `what` (e.g. "run"), or fail at
    /// once with a message naming the process that holds it.
    pub fn acquire(dir: &Path, what: &str) -> anyhow::Result<FolderLock> {
        if !dir.is_dir() {
            bail!("{} is not a folder", dir.display());
        }
        let path = dir.join(LOCK);
        // Never through a link, never a FIFO or device: a planted
        // `.physrc.lock` link would otherwise be read out and emptied.
        let mut file = crate::files::open_rw(&path, true, false)
            .with_context(|| format!("cannot open the lock file {}", path.display()))?;
        let mut holder = String::new();
        let _ = (&mut file).take(4096).read_to_string(&mut holder);
        let holder = holder.trim().to_string();
        if !try_lock(&file)? {
            let who = if holder.is_empty() {
                "another physrc process".to_string()
            } else {
                holder
            };
            bail!(
                "{} is in use by {who}; wait for it to finish or use another output folder",
                dir.display()
            );
        }
        if !holder.is_empty() {
            crate::say!(
                "note: took over the lock of {} left by {holder}, which is no longer running",
                dir.display()
            );
        }
        let me = format!(
            "pid {} ({}, `{}`)",
            std::process::id(),
            what,
            std::env::args().collect::<Vec<_>>().join(" ")
        );
        file.set_len(0)?;
        file.seek(SeekFrom::Start(0))?;
        file.write_all(me.as_bytes())?;
        file.flush()?;
        Ok(FolderLock { file, path })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Who holds the lock of `dir`, if anyone: for readers that must not read a
/// folder being written (`merge` of a shard still running) but do not write
/// it themselves. Creates nothing; a folder without a lock file is free.
#[cfg(unix)]
pub fn holder(dir: &Path) -> anyhow::Result<Option<String>> {
    use std::os::unix::io::AsRawFd;
    let path = dir.join(LOCK);
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK);
    }
    let mut file = match options.open(&path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(e).with_context(|| format!("cannot open the lock file {}", path.display()))
        }
    };
    if !file.metadata()?.is_file() {
        bail!("the lock file {} is not a regular file", path.display());
    }
    // SAFETY: flock takes a file descriptor we own and an integer flag.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_SH | libc::LOCK_NB) };
    if rc == 0 {
        return Ok(None);
    }
    if std::io::Error::last_os_error().raw_os_error() != Some(libc::EWOULDBLOCK) {
        return Ok(None);
    }
    let mut text = String::new();
    let _ = (&mut file).take(4096).read_to_string(&mut text);
    let text = text.trim();
    Ok(Some(if text.is_empty() {
        "another physrc process".to_string()
    } else {
        text.to_string()
    }))
}

#[cfg(not(unix))]
pub fn holder(_dir: &Path) -> anyhow::Result<Option<String>> {
    Ok(None)
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Emptied while still locked: a finished holder is not "stale".
        let _ = self.file.set_len(0);
    }
}

/// Take the lock without waiting; false if another open file holds it.
#[cfg(unix)]
fn try_lock(file: &File) -> anyhow::Result<bool> {
    use std::os::unix::io::AsRawFd;
    // SAFETY: flock takes a file descriptor we own and an integer flag.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if rc == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        return Ok(false);
    }
    Err(e).context("cannot lock the output folder")
}

#[cfg(not(unix))]
fn try_lock(file: &File) -> anyhow::Result<bool> {
    match file.try_lock() {
        Ok(()) => Ok(true),
        Err(std::fs::TryLockError::WouldBlock) => Ok(false),
        Err(std::fs::TryLockError::Error(e)) => Err(e).context("cannot lock the output folder"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_naming_the_first_and_freed_on_drop() {
        let dir = std::env::temp_dir().join(format!("physrc-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let first = FolderLock::acquire(&dir, "run").unwrap();
        let err = FolderLock::acquire(&dir, "report").unwrap_err().to_string();
        assert!(
            err.contains(&format!("in use by pid {} (run,", std::process::id())),
            "{err}"
        );
        drop(first);
        assert_eq!(std::fs::read_to_string(dir.join(LOCK)).unwrap(), "");
        let again = FolderLock::acquire(&dir, "report").unwrap();
        assert!(again.path().ends_with(LOCK));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(unix)]
    #[test]
    fn a_lock_file_that_is_a_link_is_refused_and_its_target_untouched() {
        let dir = std::env::temp_dir().join(format!("physrc-lock-link-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let victim = dir.join("victim");
        std::fs::write(&victim, "secret").unwrap();
        let out = dir.join("out");
        std::fs::create_dir(&out).unwrap();
        std::os::unix::fs::symlink(&victim, out.join(LOCK)).unwrap();
        let err = format!("{:#}", FolderLock::acquire(&out, "run").unwrap_err());
        assert!(
            err.contains(LOCK) && err.contains("a symbolic link"),
            "{err}"
        );
        assert!(!err.contains("secret"), "{err}");
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "secret");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

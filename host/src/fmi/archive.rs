//! The FMU archive on disk: read its model description and unpack it once
//! into a cache folder named by the archive's content hash, so every process
//! (sweep workers included) loads the same files and nothing is unpacked twice.

use std::io::Read;
use std::path::{Path, PathBuf};

/// The cache root: `PHYSRC_FMU_CACHE`, else `<tmp>/physrc-fmu-cache`.
pub fn cache_root() -> PathBuf {
    std::env::var_os("PHYSRC_FMU_CACHE")
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("physrc-fmu-cache"))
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

/// Read `path`, check it is a zip with a model description, and unpack it
/// into the cache unless an earlier call already did.
pub fn unpack(path: &Path) -> Result<Unpacked, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read the file: {e}"))?;
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(&bytes[..]))
        .map_err(|e| format!("not a zip archive ({e})"))?;
    let mut model_description = String::new();
    zip.by_name("modelDescription.xml")
        .map_err(|_| "the archive has no modelDescription.xml".to_string())?
        .read_to_string(&mut model_description)
        .map_err(|e| format!("cannot read modelDescription.xml: {e}"))?;
    let dir = cache_root().join(content_hash(&bytes));
    if !dir.join("modelDescription.xml").is_file() {
        // Unpack beside the final folder and rename, so a concurrent process
        // never sees a half-written FMU.
        let partial = dir.with_extension(format!("partial-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&partial);
        std::fs::create_dir_all(&partial)
            .map_err(|e| format!("cannot create the cache folder {}: {e}", partial.display()))?;
        zip.extract(&partial)
            .map_err(|e| format!("cannot unpack into {}: {e}", partial.display()))?;
        if std::fs::rename(&partial, &dir).is_err() {
            // Another process won the race; its copy is identical.
            let _ = std::fs::remove_dir_all(&partial);
        }
    }
    Ok(Unpacked {
        dir,
        model_description,
    })
}

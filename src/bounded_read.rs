//! Reading an input file with a size limit, enforced while reading: a scene, run config,
//! URDF or mesh pointed at `/dev/zero` is an error naming the limit instead of gigabytes of
//! memory, and a FIFO or device is refused before it is opened (opening a FIFO blocks until
//! a writer comes, for ever if none does).

use std::io::{self, Read};
use std::path::Path;

/// The limit for text inputs: run configs, scenes, truth files, URDFs.
pub const MAX_TEXT_BYTES: u64 = 16 * 1024 * 1024;
/// The limit for meshes.
pub const MAX_MESH_BYTES: u64 = 256 * 1024 * 1024;

/// Refuses what is not a regular file (after following links), before anything opens it.
pub fn require_regular_file(path: &Path) -> io::Result<()> {
    let meta = std::fs::metadata(path)?;
    if meta.is_file() {
        Ok(())
    } else {
        Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            if meta.is_dir() {
                "a folder, not a file".to_string()
            } else {
                "not a regular file (a FIFO, socket or device): refused before opening".to_string()
            },
        ))
    }
}

/// The bytes of the regular file at `path`, at most `limit` of them.
pub fn read_bounded(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    require_regular_file(path)?;
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    // The length can lie (`/proc` files report 0): the read itself is capped.
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("larger than the limit of {} MiB", limit >> 20),
        ));
    }
    Ok(bytes)
}

/// [`read_bounded`] as UTF-8 text.
pub fn read_bounded_string(path: &Path, limit: u64) -> io::Result<String> {
    String::from_utf8(read_bounded(path, limit)?)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "not UTF-8 text"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_past_the_limit_is_refused_and_so_are_devices_and_folders() {
        let path = std::env::temp_dir().join(format!("imt-bounded-{}", std::process::id()));
        std::fs::write(&path, vec![b'x'; 3 << 20]).unwrap();
        let err = read_bounded(&path, 1 << 20).unwrap_err();
        assert!(err.to_string().contains("limit of 1 MiB"), "{err}");
        assert_eq!(read_bounded(&path, 4 << 20).unwrap().len(), 3 << 20);
        let _ = std::fs::remove_file(&path);
        if Path::new("/dev/zero").exists() {
            let err = read_bounded(Path::new("/dev/zero"), 1 << 20).unwrap_err();
            assert!(err.to_string().contains("not a regular file"), "{err}");
        }
        let err = read_bounded(Path::new("/"), 1 << 20).unwrap_err();
        assert!(err.to_string().contains("folder"), "{err}");
    }
}

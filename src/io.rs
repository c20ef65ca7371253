//! File output that never leaves a half-written file: write to a temporary name in the same
//! directory, flush, then rename over the destination.

use std::io::Write;
use std::path::{Path, PathBuf};

/// An I/O failure, naming the path.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {error}")]
pub struct IoError {
    /// The file concerned.
    pub path: PathBuf,
    /// The cause.
    pub error: std::io::Error,
}

/// Writes `bytes` to `path` atomically (temporary file + rename).
///
/// # Errors
/// The directory is missing or not writable, or the disk is full; the old file, if any, is
/// left as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let err = |error| IoError {
        path: path.to_path_buf(),
        error,
    };
    let name = path
        .file_name()
        .ok_or_else(|| err(std::io::Error::other("not a file name")))?;
    let tmp = path.with_file_name(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(err)
}

/// Encodes an RGB image as PNG and writes it atomically.
///
/// # Errors
/// As [`write_atomic`], or the buffer does not match the size.
pub fn write_png(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<(), IoError> {
    use image::ImageEncoder;
    let expected = width as usize * height as usize * 3;
    if rgb.len() != expected {
        return Err(IoError {
            path: path.to_path_buf(),
            error: std::io::Error::other(format!(
                "RGB buffer of {} bytes does not match {width}x{height} ({expected} bytes)",
                rgb.len()
            )),
        });
    }
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| IoError {
            path: path.to_path_buf(),
            error: std::io::Error::other(e.to_string()),
        })?;
    write_atomic(path, &out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"old").unwrap();
        // a bad PNG (buffer too short) must not touch the file
        let e = write_png(&p, &[0u8; 5], 4, 4).unwrap_err();
        assert!(e.to_string().contains("a.txt"), "{e}");
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        // nor may a missing directory
        let q = dir.path().join("missing").join("b.txt");
        assert!(write_atomic(&q, b"x").is_err());
        write_atomic(&p, b"new").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        let leftovers = std::fs::read_dir(dir.path()).unwrap().count();
        assert_eq!(leftovers, 1);
    }
}

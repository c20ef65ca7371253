//! Writing PNG images atomically, for every image the project saves (top-down maps, previews,
//! frames).
//!
//! The image is encoded in memory first, then written to a temporary file in the destination's
//! directory, flushed to disk, and renamed over the destination. A failure at any step leaves
//! whatever was at the destination before untouched and removes the temporary file.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder, RgbImage};

/// Why an image could not be saved. Every variant names the path it concerns.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderIoError {
    /// The destination has no file name (it is empty, `/` or ends in `..`).
    #[error("cannot save an image to {path}: the path has no file name")]
    NoFileName {
        /// The destination asked for.
        path: PathBuf,
    },
    /// The image could not be encoded as PNG (for example, it has zero width or height).
    #[error("cannot encode the image for {path} as PNG: {source}")]
    Encode {
        /// The destination asked for.
        path: PathBuf,
        /// The encoder's error.
        source: image::ImageError,
    },
    /// The temporary file could not be created, written or flushed.
    #[error("cannot write the temporary file {path}: {source}")]
    Write {
        /// The temporary file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The temporary file could not be renamed over the destination.
    #[error("cannot move {from} to {path}: {source}")]
    Rename {
        /// The temporary file (already removed again).
        from: PathBuf,
        /// The destination asked for.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
}

/// Encodes `img` as PNG and writes it to `path`, replacing any file there only once the new one
/// is complete on disk.
///
/// # Errors
/// [`RenderIoError::NoFileName`] if `path` names no file, [`RenderIoError::Encode`] if the image
/// cannot be encoded (nothing is written), [`RenderIoError::Write`] if the temporary file in the
/// destination's directory cannot be created or written (a missing or read-only directory, a
/// full disk), [`RenderIoError::Rename`] if it cannot replace the destination (for example, a
/// directory is there). In every case the destination is left as it was.
pub fn save_png_atomic(path: &Path, img: &RgbImage) -> Result<(), RenderIoError> {
    let name = path.file_name().ok_or_else(|| RenderIoError::NoFileName {
        path: path.to_path_buf(),
    })?;
    let encoded = encode_png(img).map_err(|source| RenderIoError::Encode {
        path: path.to_path_buf(),
        source,
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let (tmp_path, mut file) = create_temp(dir, &name.to_string_lossy())?;
    let written = file
        .write_all(&encoded)
        .and_then(|()| file.sync_all())
        .map_err(|source| RenderIoError::Write {
            path: tmp_path.clone(),
            source,
        });
    drop(file);
    let result = written.and_then(|()| {
        fs::rename(&tmp_path, path).map_err(|source| RenderIoError::Rename {
            from: tmp_path.clone(),
            path: path.to_path_buf(),
            source,
        })
    });
    if result.is_err() {
        // best effort: the error that matters is the one already in `result`
        let _ = fs::remove_file(&tmp_path);
    }
    result
}

/// PNG bytes of `img`.
fn encode_png(img: &RgbImage) -> Result<Vec<u8>, image::ImageError> {
    let mut bytes = Vec::new();
    PngEncoder::new(&mut bytes).write_image(
        img.as_raw(),
        img.width(),
        img.height(),
        ExtendedColorType::Rgb8,
    )?;
    Ok(bytes)
}

/// Creates a new, unique temporary file in `dir` whose name starts with (at most 64 bytes of)
/// `name` and ends in `.tmp`.
fn create_temp(dir: &Path, name: &str) -> Result<(PathBuf, File), RenderIoError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let stem: String = name
        .char_indices()
        .take_while(|(i, c)| i + c.len_utf8() <= 64)
        .map(|(_, c)| c)
        .collect();
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp_path = dir.join(format!(".{stem}.{}.{n}.tmp", std::process::id()));
        match OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp_path)
        {
            Ok(file) => return Ok((tmp_path, file)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(source) => {
                return Err(RenderIoError::Write {
                    path: tmp_path,
                    source,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    fn gradient(w: u32, h: u32) -> RgbImage {
        RgbImage::from_fn(w, h, |x, y| image::Rgb([x as u8, y as u8, (x * y) as u8]))
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn writes_a_png_that_decodes_to_the_same_pixels() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("map.png");
        let img = gradient(37, 21);
        save_png_atomic(&path, &img).unwrap();
        let back = image::open(&path).unwrap().to_rgb8();
        assert_eq!(back, img);
        assert_eq!(entries(dir.path()), ["map.png"]);
        // overwriting replaces the content
        let other = gradient(5, 6);
        save_png_atomic(&path, &other).unwrap();
        assert_eq!(image::open(&path).unwrap().to_rgb8(), other);
        assert_eq!(entries(dir.path()), ["map.png"]);
    }

    #[test]
    fn encoding_failure_leaves_the_old_file_intact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("map.png");
        fs::write(&path, b"old contents").unwrap();
        let err = save_png_atomic(&path, &RgbImage::new(0, 4)).unwrap_err();
        assert!(matches!(err, RenderIoError::Encode { .. }), "{err:?}");
        assert!(err.to_string().contains("map.png"), "{err}");
        assert_eq!(fs::read(&path).unwrap(), b"old contents");
        assert_eq!(entries(dir.path()), ["map.png"]);
    }

    #[test]
    fn rename_failure_removes_the_temporary_file() {
        // a non-empty directory at the destination cannot be replaced by a file, even by root
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("map.png");
        fs::create_dir(&path).unwrap();
        fs::write(path.join("keep"), b"x").unwrap();
        let err = save_png_atomic(&path, &gradient(3, 3)).unwrap_err();
        assert!(matches!(err, RenderIoError::Rename { .. }), "{err:?}");
        assert!(err.to_string().contains("map.png"), "{err}");
        assert_eq!(entries(dir.path()), ["map.png"]);
        assert_eq!(fs::read(path.join("keep")).unwrap(), b"x");
    }

    #[test]
    fn read_only_directory_leaves_the_old_file_intact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("map.png");
        fs::write(&path, b"old contents").unwrap();
        fs::set_permissions(dir.path(), fs::Permissions::from_mode(0o555)).unwrap();
        let probe_allowed = File::create(dir.path().join("probe")).is_ok();
        let result = save_png_atomic(&path, &gradient(3, 3));
        fs::set_permissions(dir.path(), fs::Permissions::from_mode(0o755)).unwrap();
        if probe_allowed {
            // running as root: permissions do not bind, so there is no failure to observe
            eprintln!("skipped: the read-only directory is writable for this user");
            return;
        }
        let err = result.unwrap_err();
        assert!(matches!(err, RenderIoError::Write { .. }), "{err:?}");
        assert_eq!(fs::read(&path).unwrap(), b"old contents");
        assert_eq!(entries(dir.path()), ["map.png"]);
    }

    #[test]
    fn missing_directory_and_missing_name_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no/such/dir/map.png");
        let err = save_png_atomic(&path, &gradient(2, 2)).unwrap_err();
        assert!(matches!(err, RenderIoError::Write { .. }), "{err:?}");
        assert!(err.to_string().contains("no/such/dir"), "{err}");
        let err = save_png_atomic(Path::new("/"), &gradient(2, 2)).unwrap_err();
        assert!(matches!(err, RenderIoError::NoFileName { .. }), "{err:?}");
    }

    #[test]
    fn long_names_keep_the_temporary_name_short() {
        let dir = tempfile::tempdir().unwrap();
        let name = format!("{}.png", "é".repeat(100)); // 204 bytes, temp name stays < 255
        let path = dir.path().join(&name);
        save_png_atomic(&path, &gradient(2, 2)).unwrap();
        assert_eq!(entries(dir.path()), [name]);
    }
}

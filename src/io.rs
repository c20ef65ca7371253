//! File output that never leaves a half-written file: write to a temporary name in the same
//! directory, flush, then rename over the destination. And append-only JSONL streams: one
//! `write_all` + `fsync` per line ([`JsonlAppender`]), so a crash leaves at most one torn last
//! line, which readers ([`read_jsonl`]) skip and the appender cuts off before writing again.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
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

/// The environment variable naming the folder that holds promptnav's shipped files (`models/`,
/// `scripts/`), for a binary installed away from its checkout.
pub const HOME_VAR: &str = "PROMPTNAV_HOME";

/// The folders a relative path to a shipped file is looked up in, in order: the working
/// directory, `$PROMPTNAV_HOME` when set, then the executable's folder and up to three folders
/// above it (so `target/release/promptnav` finds its checkout and `/opt/promptnav/bin/promptnav`
/// finds `/opt/promptnav`). Nothing here depends on where the binary was built.
pub fn search_roots() -> Vec<PathBuf> {
    let mut roots = vec![PathBuf::from(".")];
    if let Some(home) = std::env::var_os(HOME_VAR).filter(|h| !h.is_empty()) {
        roots.push(PathBuf::from(home));
    }
    if let Some(exe) = std::env::current_exe()
        .ok()
        .and_then(|e| e.canonicalize().ok())
    {
        roots.extend(exe.ancestors().skip(1).take(4).map(Path::to_path_buf));
    }
    roots
}

/// Where the shipped file or folder `path` (such as `models/encoder-cpu/trunk.pt`, as
/// checkpoints record it) is: an absolute `path` as it is, a relative one under the first of
/// [`search_roots`] that holds it (the working directory first).
///
/// # Errors
/// Found nowhere: the error lists every place looked and names [`HOME_VAR`].
pub fn locate(path: &Path) -> Result<PathBuf, IoError> {
    // joining an absolute path onto a root gives the path itself
    let roots = if path.is_absolute() {
        vec![PathBuf::new()]
    } else {
        search_roots()
    };
    let tried: Vec<PathBuf> = roots.iter().map(|r| r.join(path)).collect();
    if let Some(found) = tried.iter().find(|p| p.exists()) {
        return Ok(found.clone());
    }
    let list: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
    Err(IoError {
        path: path.to_path_buf(),
        error: std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!(
                "not found; looked in {} (set {HOME_VAR} to the folder holding promptnav's \
                 models/ and scripts/)",
                list.join(", ")
            ),
        ),
    })
}

/// Returns the allocator's free pages to the operating system (glibc's `malloc_trim(0)`, over
/// every arena), so that a resident size read next counts live memory and not memory freed but
/// kept for reuse. `false` where the C library is not glibc (nothing is done there).
pub fn trim_allocator() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        extern "C" {
            fn malloc_trim(pad: usize) -> std::os::raw::c_int;
        }
        // SAFETY: malloc_trim takes no pointer and only returns free pages of glibc's own
        // arenas; it is thread-safe (each arena is locked while it is trimmed).
        unsafe { malloc_trim(0) };
        true
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

/// This process's resident set size in MiB (`VmRSS` of `/proc/self/status`); `None` where
/// the file is missing (not Linux) or has no such line.
pub fn resident_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Writes `bytes` to `path` atomically: a temporary file with a name unique to this call in the
/// same directory, synced, renamed over the destination, then the directory synced so the
/// rename itself survives a crash. Two threads writing one path cannot collide; the last
/// rename wins whole.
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
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    // the mode `File::create` gives (0o666 less the umask), not tempfile's private 0o600
    let mut tmp = tempfile::Builder::new()
        .prefix(&format!(".{}.", name.to_string_lossy()))
        .suffix(".tmp")
        .permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666))
        .tempfile_in(dir)
        .map_err(err)?;
    tmp.write_all(bytes).map_err(err)?;
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(path).map_err(|e| err(e.error))?;
    // the rename is durable once the directory entry is (a no-op where directories cannot be
    // opened for syncing)
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Encodes an RGB image (`(height x width x 3) u8`) as PNG bytes.
///
/// # Errors
/// The buffer does not match the size.
pub fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, std::io::Error> {
    use image::ImageEncoder;
    let expected = width as usize * height as usize * 3;
    if rgb.len() != expected {
        return Err(std::io::Error::other(format!(
            "RGB buffer of {} bytes does not match {width}x{height} ({expected} bytes)",
            rgb.len()
        )));
    }
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| std::io::Error::other(e.to_string()))?;
    Ok(out)
}

/// Encodes an RGB image as PNG and writes it atomically.
///
/// # Errors
/// As [`write_atomic`], or the buffer does not match the size.
pub fn write_png(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<(), IoError> {
    let out = encode_png(rgb, width, height).map_err(|error| IoError {
        path: path.to_path_buf(),
        error,
    })?;
    write_atomic(path, &out)
}

/// A last line without its newline (an interrupted append): its 1-based line number and length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TornLine {
    /// 1-based line number.
    pub line: usize,
    /// Length in bytes.
    pub bytes: usize,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> IoError + '_ {
    move |error| IoError {
        path: path.to_path_buf(),
        error,
    }
}

/// Numbered lines `(1-based line number, text)`.
pub type Lines = Vec<(usize, String)>;

/// The complete lines of a JSONL file, blank lines skipped, and the torn last line, if any (a
/// non-blank tail without a newline).
///
/// # Errors
/// The file cannot be read, or a complete line is not UTF-8 (the error names the line).
pub fn read_jsonl(path: &Path) -> Result<(Lines, Option<TornLine>), IoError> {
    let mut bytes = Vec::new();
    File::open(path)
        .and_then(|mut f| f.read_to_end(&mut bytes))
        .map_err(io_err(path))?;
    let (complete, torn) = match bytes.iter().rposition(|&b| b == b'\n') {
        Some(i) => bytes.split_at(i + 1),
        None => bytes.split_at(0),
    };
    let complete_lines = complete.split(|&b| b == b'\n').count().saturating_sub(1);
    let torn = (!torn.iter().all(u8::is_ascii_whitespace)).then_some(TornLine {
        line: complete_lines + 1,
        bytes: torn.len(),
    });
    let mut lines = Vec::new();
    for (i, raw) in complete.split(|&b| b == b'\n').enumerate() {
        let text = std::str::from_utf8(raw).map_err(|e| IoError {
            path: path.to_path_buf(),
            error: std::io::Error::other(format!("line {}: not UTF-8: {e}", i + 1)),
        })?;
        if !text.trim().is_empty() {
            lines.push((i + 1, text.to_string()));
        }
    }
    Ok((lines, torn))
}

/// Appends lines to a JSONL file, each with one `write_all`, then flush and `fsync`.
#[derive(Debug)]
pub struct JsonlAppender {
    file: File,
    path: PathBuf,
}

impl JsonlAppender {
    /// Opens (or creates) `path` for appending. A torn last line left by a crash is cut off
    /// first, so the next line starts on a line of its own; it is returned for a warning.
    ///
    /// # Errors
    /// The file cannot be opened, read or truncated.
    pub fn open(path: &Path) -> Result<(JsonlAppender, Option<TornLine>), IoError> {
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(io_err(path))?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io_err(path))?;
        let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let torn = (keep < bytes.len()).then(|| TornLine {
            line: bytes[..keep].iter().filter(|&&b| b == b'\n').count() + 1,
            bytes: bytes.len() - keep,
        });
        if torn.is_some() {
            file.set_len(keep as u64)
                .and_then(|()| file.sync_all())
                .map_err(io_err(path))?;
        }
        Ok((
            JsonlAppender {
                file,
                path: path.to_path_buf(),
            },
            torn,
        ))
    }

    /// The file appended to.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends `value` as one JSON line (newline added), then flushes and `fsync`s.
    ///
    /// # Errors
    /// The value cannot be serialised, or the write fails.
    pub fn append<T: serde::Serialize>(&mut self, value: &T) -> Result<(), IoError> {
        let mut line = serde_json::to_string(value)
            .map_err(|e| io_err(&self.path)(std::io::Error::other(e)))?;
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.flush())
            .and_then(|()| self.file.sync_data())
            .map_err(io_err(&self.path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concurrent_atomic_writes_of_one_path_never_collide_or_tear() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        let contents: Vec<Vec<u8>> = (0..8u8).map(|i| vec![b'a' + i; 200_000]).collect();
        std::thread::scope(|s| {
            for c in &contents {
                let path = &path;
                s.spawn(move || {
                    for _ in 0..5 {
                        write_atomic(path, c).unwrap();
                    }
                });
            }
        });
        let last = std::fs::read(&path).unwrap();
        assert!(
            contents.contains(&last),
            "the file is one writer's bytes, whole"
        );
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["out.json"], "no temporary file is left behind");
    }

    #[test]
    fn atomic_writes_get_the_mode_file_create_gives() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        write_atomic(&dir.path().join("a"), b"x").unwrap();
        File::create(dir.path().join("b")).unwrap();
        let mode = |n: &str| {
            std::fs::metadata(dir.path().join(n))
                .unwrap()
                .permissions()
                .mode()
                & 0o777
        };
        assert_eq!(mode("a"), mode("b"));
    }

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

    #[test]
    fn jsonl_appends_whole_lines_and_cuts_a_torn_tail() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.jsonl");
        {
            let (mut w, torn) = JsonlAppender::open(&p).unwrap();
            assert!(torn.is_none());
            w.append(&serde_json::json!({"a": 1})).unwrap();
            w.append(&serde_json::json!({"a": 2})).unwrap();
        }
        // a crash in the middle of a third line
        let mut f = OpenOptions::new().append(true).open(&p).unwrap();
        f.write_all(b"{\"a\": 3").unwrap();
        let (lines, torn) = read_jsonl(&p).unwrap();
        assert_eq!(
            lines,
            vec![(1, "{\"a\":1}".into()), (2, "{\"a\":2}".into())]
        );
        assert_eq!(torn, Some(TornLine { line: 3, bytes: 7 }));
        let (mut w, torn) = JsonlAppender::open(&p).unwrap();
        assert_eq!(torn, Some(TornLine { line: 3, bytes: 7 }));
        w.append(&serde_json::json!({"a": 4})).unwrap();
        let (lines, torn) = read_jsonl(&p).unwrap();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[2], (3, "{\"a\":4}".into()));
        assert!(torn.is_none());
    }
}

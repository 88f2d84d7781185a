//! Writing results: to stdout or to a file that appears whole or not at all.

use crate::error::{CliError, CliResult};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `contents` to `path` atomically: into a temporary file beside it, then renamed,
/// so an interrupted or failed run leaves no partial file.
///
/// Only a regular file (or a new path) is replaced that way. A path that names a
/// device, a pipe or a socket (`/dev/null`, a FIFO read by another program) is written
/// in place: renaming over it would replace it by a regular file, which for
/// `/dev/null` breaks every program that reads or writes it afterwards. A symbolic
/// link is followed, so the file it points to is replaced and the link stays.
pub fn write_atomic(path: &Path, contents: &[u8]) -> CliResult {
    write_atomic_with(path, |w| w.write_all(contents))
}

/// Like [`write_atomic`], with the contents produced by a writer callback (for streams).
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut (dyn Write + Send)) -> std::io::Result<()>,
) -> CliResult {
    // A link is replaced through its target; any other path keeps the user's spelling
    // in messages. A dangling link cannot be resolved and is replaced itself.
    let resolved;
    let is_link = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink());
    let path = match std::fs::canonicalize(path) {
        Ok(real) if is_link => {
            resolved = real;
            resolved.as_path()
        }
        _ => path,
    };
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() && !meta.is_dir() {
            return write_in_place(path, fill);
        }
    }
    let (dir, name) = writable(path)?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let _registered = crate::interrupt::register(&tmp);
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        drop(w);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(CliError::failure(format!(
            "cannot write {}: {e}",
            path.display()
        )));
    }
    Ok(())
}

/// Writes straight into `path`, a device, pipe or socket that cannot be replaced.
fn write_in_place(
    path: &Path,
    fill: impl FnOnce(&mut (dyn Write + Send)) -> std::io::Result<()>,
) -> CliResult {
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::OpenOptions::new().write(true).open(path)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()
    })();
    result.map_err(|e| CliError::failure(format!("cannot write {}: {e}", path.display())))
}

/// Refuses, before any work, a file path that [`write_atomic`] could not write: one in
/// a directory that does not exist, one that names a directory, or one whose directory
/// does not let this process create a file (read-only, no permission, a full disk).
///
/// The last is found by doing what [`write_atomic`] will do: creating a temporary file
/// beside the path, then removing it at once. Asking for permissions instead would be
/// wrong for root, for ACLs and for read-only mounts. A device, pipe or socket is
/// written in place and not probed.
pub fn check_writable(path: &Path) -> CliResult {
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() && !meta.is_dir() {
            return Ok(());
        }
    }
    let (dir, name) = writable(path)?;
    let probe = dir.join(format!(
        ".{}.probe-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let created = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe);
    match created {
        Ok(file) => {
            let _registered = crate::interrupt::register(&probe);
            drop(file);
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(CliError::input(format!(
            "cannot write {}: cannot create a file in {}: {e}",
            path.display(),
            dir.display()
        ))),
    }
}

/// The directory and the file name of a path [`write_atomic`] can write.
fn writable(path: &Path) -> CliResult<(PathBuf, &std::ffi::OsStr)> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(CliError::input(format!(
            "cannot write {}: the directory {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    let is_dir_path = path.as_os_str().as_encoded_bytes().ends_with(b"/");
    if path.is_dir() || is_dir_path {
        return Err(CliError::input(format!(
            "cannot write {}: it names a directory; give a file path",
            path.display()
        )));
    }
    let name = path.file_name().ok_or_else(|| {
        CliError::input(format!("cannot write {}: not a file path", path.display()))
    })?;
    Ok((dir, name))
}

/// Prints to stdout, reporting a closed pipe as an error rather than panicking.
pub fn print_stdout(text: &str) -> CliResult {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .map_err(|e| CliError::failure(format!("cannot write to stdout: {e}")))
}

/// JSON text of a value, pretty-printed, with a final newline.
pub fn json_text<T: serde::Serialize>(value: &T) -> CliResult<String> {
    serde_json::to_string_pretty(value)
        .map(|s| s + "\n")
        .map_err(|e| CliError::failure(format!("cannot encode JSON: {e}")))
}

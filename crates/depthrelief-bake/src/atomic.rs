//! Writing files all-or-nothing: into a temporary file beside the target, renamed over it only
//! once complete, so a failed write leaves no partial output behind.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `path` through `fill`, atomically: the bytes go to a hidden temporary file in the
/// same folder, which is renamed to `path` only when `fill` and the flush succeed; on any error
/// the temporary file is removed and `path` is untouched.
///
/// # Errors
/// Any I/O error, or the error `fill` returns.
pub fn write_atomic<E>(
    path: &Path,
    fill: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<(), E>,
) -> Result<(), E>
where
    E: From<std::io::Error>,
{
    let tmp = temp_path(path);
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        w.into_inner()
            .map_err(std::io::IntoInnerError::into_error)?
            .sync_all()?;
        std::fs::rename(&tmp, path)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `bytes` to `path` atomically (see [`write_atomic`]).
///
/// # Errors
/// Any I/O error.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// Writes a set of files into `dir` all-or-nothing: every target must be a file or absent,
/// every file goes to a temporary beside its target first, and only when all of them are
/// written are they renamed into place (on an error, the temporaries are removed and no target
/// has changed, unless a rename itself fails midway, which leaves the earlier ones renamed).
/// `dir` is created if missing.
///
/// # Errors
/// A target that exists and is not a file ([`std::io::ErrorKind::AlreadyExists`], naming it), or
/// any I/O error, with the path in its message.
pub fn write_set_atomic(dir: &Path, files: &[(&str, &[u8])]) -> std::io::Result<()> {
    let named = |e: std::io::Error, p: &Path| {
        std::io::Error::new(e.kind(), format!("{}: {e}", p.display()))
    };
    std::fs::create_dir_all(dir).map_err(|e| named(e, dir))?;
    for (name, _) in files {
        let target = dir.join(name);
        if target.exists() && !target.is_file() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                format!(
                    "{}: exists and is not a file; nothing written",
                    target.display()
                ),
            ));
        }
    }
    let temps: Vec<PathBuf> = files.iter().map(|(n, _)| temp_path(&dir.join(n))).collect();
    let cleanup = || {
        for t in &temps {
            let _ = std::fs::remove_file(t);
        }
    };
    for ((name, bytes), tmp) in files.iter().zip(&temps) {
        if let Err(e) = std::fs::write(tmp, bytes) {
            cleanup();
            return Err(named(e, &dir.join(name)));
        }
    }
    for ((name, _), tmp) in files.iter().zip(&temps) {
        if let Err(e) = std::fs::rename(tmp, dir.join(name)) {
            cleanup();
            return Err(named(e, &dir.join(name)));
        }
    }
    Ok(())
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_owned());
    let tmp = format!(".{name}.tmp-{}", std::process::id());
    path.with_file_name(tmp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.bin");
        let r: Result<(), std::io::Error> = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("boom"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        write_bytes_atomic(&p, b"ok").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"ok");
    }

    #[test]
    fn set_is_all_or_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        write_set_atomic(&out, &[("a.txt", b"1"), ("b.txt", b"2")]).unwrap();
        assert_eq!(std::fs::read(out.join("b.txt")).unwrap(), b"2");
        // A target that is a folder: nothing changes, no temporary is left.
        std::fs::create_dir(out.join("c.txt")).unwrap();
        let e = write_set_atomic(&out, &[("a.txt", b"new"), ("c.txt", b"3")]).unwrap_err();
        assert!(e.to_string().contains("c.txt"), "{e}");
        assert_eq!(std::fs::read(out.join("a.txt")).unwrap(), b"1");
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 3);
    }
}

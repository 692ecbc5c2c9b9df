//! File I/O for the command line: reading with the path in the error, and atomic writes
//! (a temporary file in the same folder, renamed into place), so no reader ever sees a
//! half-written file.

use std::path::{Path, PathBuf};

use anyhow::Context;

/// A file the user named that cannot be read as text: bad input.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// Missing, unreadable, a folder.
    #[error("cannot read {}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Not UTF-8: where the first byte that is not.
    #[error(
        "{} is not UTF-8 text: byte {offset} (line {line}, column {column}) is not valid UTF-8",
        path.display()
    )]
    NotUtf8 {
        path: PathBuf,
        /// From 0, in the file.
        offset: usize,
        /// From 1.
        line: usize,
        /// From 1, in bytes.
        column: usize,
    },
}

/// Reads a whole text file the user named. Fails when it cannot be read or is not UTF-8,
/// naming the path (and where the bad byte is).
pub fn read_text(path: &Path) -> Result<String, ReadError> {
    let bytes = std::fs::read(path).map_err(|source| ReadError::Io {
        path: path.to_owned(),
        source,
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..offset];
        let line_start = before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        ReadError::NotUtf8 {
            path: path.to_owned(),
            offset,
            line: before.iter().filter(|&&b| b == b'\n').count() + 1,
            column: offset - line_start + 1,
        }
    })
}

/// Writes `contents` to `path` atomically: a temporary file beside it, then a rename.
///
/// Fails when the folder cannot take the temporary file or the rename fails; `path` is then
/// untouched.
pub fn write_atomic(path: &Path, contents: &[u8]) -> anyhow::Result<()> {
    use std::io::Write;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut builder = tempfile::Builder::new();
    // A finished file is readable by all, like one written in place (tempfile's default
    // is owner-only, right for secrets, wrong for missions meant for other tools).
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o644));
    let mut tmp = builder
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
    tmp.write_all(contents)
        .and_then(|()| tmp.as_file().sync_all())
        .with_context(|| format!("cannot write {}", path.display()))?;
    tmp.persist(path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporaries() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/out.txt");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "two");
        let entries = std::fs::read_dir(path.parent().unwrap()).unwrap().count();
        assert_eq!(entries, 1);
    }

    #[test]
    fn read_error_names_the_path() {
        let err = read_text(Path::new("/no/such/file.toml")).unwrap_err();
        assert!(err.to_string().contains("/no/such/file.toml"), "{err}");
    }

    #[test]
    fn a_file_that_is_not_utf8_says_where() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("latin1.toml");
        std::fs::write(&path, b"name = \"ok\"\nuser = \"Jos\xe9\"\n").unwrap();
        let err = read_text(&path).unwrap_err();
        assert!(
            matches!(
                err,
                ReadError::NotUtf8 {
                    offset: 23,
                    line: 2,
                    column: 12,
                    ..
                }
            ),
            "{err:?}"
        );
        let text = err.to_string();
        assert!(
            text.contains("latin1.toml") && text.contains("byte 23 (line 2, column 12)"),
            "{text}"
        );
    }
}

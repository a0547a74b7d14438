//! File-system helpers shared by every stage: atomic writes of files and of whole directories
//! ([`replace_dir`]), and readable errors.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The name prefix of the temporary file an atomic write renames into place. A writer that
/// holds its directory's lock ([`crate::lock::DirLock`]) removes such files left by a killed
/// writer.
pub const TEMP_PREFIX: &str = ".adl-tmp-";

/// Permissions asked for on creation of files (0666) and directories (0777) meant for the user
/// to keep; the process umask then applies, as for any ordinary file (0644 and 0755 under the
/// usual umask 022), instead of the 0600/0700 a temporary file would keep after its rename.
#[cfg(unix)]
pub fn ordinary(dir: bool) -> std::fs::Permissions {
    use std::os::unix::fs::PermissionsExt;
    std::fs::Permissions::from_mode(if dir { 0o777 } else { 0o666 })
}

/// A `tempfile` builder that creates with [`ordinary`] permissions.
pub fn ordinary_builder<'a, 'b>(dir: bool) -> tempfile::Builder<'a, 'b> {
    let mut b = tempfile::Builder::new();
    #[cfg(unix)]
    b.permissions(ordinary(dir));
    #[cfg(not(unix))]
    let _ = dir;
    b
}

/// Write `bytes` to `path` atomically: write a temporary file in the same directory, flush it to
/// disk, then rename it over `path`. A crash or interrupt never leaves a half-written `path`.
/// The file gets ordinary permissions (0666 less the umask), like one written in place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create directory {}", dir.display()))?;
    let mut tmp = ordinary_builder(false)
        .prefix(TEMP_PREFIX)
        .tempfile_in(dir)
        .with_context(|| format!("cannot write in directory {}", dir.display()))?;
    tmp.write_all(bytes)
        .with_context(|| format!("cannot write {}", path.display()))?;
    tmp.as_file()
        .sync_all()
        .with_context(|| format!("cannot write {}", path.display()))?;
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Serialize `value` as pretty JSON (with a trailing newline) and write it atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value).context("cannot serialize JSON")?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// Read a whole file as UTF-8, with the path in the error.
pub fn read_to_string(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

/// Read and parse a JSON file, with the path in the error.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = read_to_string(path)?;
    serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}", adl_text::escape_controls(&e.to_string())))
        .with_context(|| format!("malformed JSON in {}", path.display()))
}

/// `error` as one line: its whole chain (`{:#}`) with control characters escaped.
pub fn one_line_error(error: anyhow::Error) -> anyhow::Error {
    let message = format!("{error:#}");
    if message.chars().any(char::is_control) {
        anyhow::anyhow!("{}", adl_text::escape_controls(&message))
    } else {
        error
    }
}

/// Replace the directory `out_dir` as a whole by one holding `files` (name, content): write
/// them into a fresh temporary sibling `.<name>.new-*`, move the old directory (if any) aside
/// to `.<name>.old-*/<name>`, rename the new one into place, then remove the old one. A crash
/// leaves either directory at `out_dir` or none plus the old one aside, which
/// [`crate::lock::DirLock::acquire`] moves back (it removes the temporaries too).
pub fn replace_dir(out_dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<()> {
    let parent = out_dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent)
        .with_context(|| format!("cannot create directory {}", parent.display()))?;
    let name = out_dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model".into());
    let tmp = ordinary_builder(true)
        .prefix(&format!(".{name}.new-"))
        .tempdir_in(parent)
        .with_context(|| format!("cannot write in directory {}", parent.display()))?;
    for (file, bytes) in files {
        write_atomic(&tmp.path().join(file), bytes)?;
    }
    let old: Option<PathBuf> = if out_dir.exists() {
        if !out_dir.is_dir() {
            bail!("{} exists and is not a directory", out_dir.display());
        }
        let old = tempfile::Builder::new()
            .prefix(&format!(".{name}.old-"))
            .tempdir_in(parent)
            .with_context(|| format!("cannot write in directory {}", parent.display()))?
            .keep();
        let target = old.join(&name);
        std::fs::rename(out_dir, &target)
            .with_context(|| format!("cannot move away old {}", out_dir.display()))?;
        Some(old)
    } else {
        None
    };
    let tmp_path = tmp.keep();
    std::fs::rename(&tmp_path, out_dir)
        .with_context(|| format!("cannot move the new {} into place", out_dir.display()))?;
    if let Some(old) = old {
        std::fs::remove_dir_all(&old)
            .with_context(|| format!("cannot remove {}", old.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_atomic_replaces_whole_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a/b.txt");
        write_atomic(&path, b"first version").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        let names: Vec<_> = std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .flatten()
            .collect();
        assert_eq!(names.len(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn atomic_writes_get_the_permissions_of_an_ordinary_file() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let (atomic, plain) = (dir.path().join("atomic"), dir.path().join("plain"));
        write_atomic(&atomic, b"x").unwrap();
        std::fs::write(&plain, b"x").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(
            mode(&atomic),
            mode(&plain),
            "not the 0600 of a temporary file"
        );
        let sub = ordinary_builder(true).tempdir_in(dir.path()).unwrap();
        let plain_dir = dir.path().join("d");
        std::fs::create_dir(&plain_dir).unwrap();
        assert_eq!(mode(sub.path()), mode(&plain_dir));
    }

    #[test]
    fn replace_dir_swaps_the_whole_directory_and_leaves_no_sibling() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("model");
        replace_dir(&out, &[("a", b"1".to_vec()), ("b", b"2".to_vec())]).unwrap();
        replace_dir(&out, &[("a", b"3".to_vec())]).unwrap();
        assert_eq!(std::fs::read(out.join("a")).unwrap(), b"3");
        assert!(
            !out.join("b").exists(),
            "a file of the old directory survived"
        );
        let names: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().flatten().collect();
        assert_eq!(names.len(), 1, "temporary directories left behind");
        let file = tmp.path().join("file");
        std::fs::write(&file, b"x").unwrap();
        let err = format!("{:#}", replace_dir(&file, &[]).unwrap_err());
        assert!(err.contains("is not a directory"), "{err}");
    }
}

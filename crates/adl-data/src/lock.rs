//! One writer per output directory: an advisory lock that a command holds on the directory it
//! writes (gen-data's and merge's data set, train's model directory, figure's output) or on the
//! one file it keeps (a session's `--state` file, [`DirLock::acquire_file`]) for as long as it
//! runs, and the clean-up of what a killed writer left behind.
//!
//! The lock is `flock(2)` (std's [`File::try_lock`]) on a file beside the directory,
//! `.<name>.lock` in its parent (beside rather than inside, since train swaps the whole
//! directory). It holds the holder's process id and command line, so that a second writer is
//! refused with a one-line error naming the process it waits for. The kernel releases the lock
//! when the holder exits in any way, `kill -9` included, so a lock file left by a killed process
//! never blocks the next run: only a running process holds a lock. The lock file itself stays
//! (removing it would let two writers lock two different files of the same name).
//!
//! Once it holds the lock, a writer knows that no one else writes the directory, so what is
//! there from an earlier writer that was killed is stale: [`DirLock::acquire`] removes the
//! temporary files of interrupted atomic writes ([`crate::fsutil::TEMP_PREFIX`]) in the
//! directory and in its `progress/`, and the temporary siblings of an interrupted directory
//! swap (`.<name>.new-*`, `.<name>.old-*`); when a swap was interrupted after the old directory
//! was moved aside (to `.<name>.old-*/<name>`) and before the new one took its place, the old
//! one is moved back.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::fsutil::TEMP_PREFIX;

/// The lock of one output directory, held until dropped (or the process ends).
#[derive(Debug)]
pub struct DirLock {
    /// The directory.
    dir: PathBuf,
    /// The lock file.
    path: PathBuf,
    /// The open, locked lock file.
    _file: File,
}

/// The parent and the name of `dir`, made absolute (the parent is created).
fn parent_and_name(dir: &Path) -> Result<(PathBuf, String)> {
    let parent = dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let named = dir
        .file_name()
        .filter(|n| *n != "." && *n != "..")
        .map(|n| n.to_string_lossy().into_owned());
    match named {
        Some(name) => {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("cannot create directory {}", parent.display()))?;
            let parent = parent
                .canonicalize()
                .with_context(|| format!("cannot resolve {}", parent.display()))?;
            Ok((parent, name))
        }
        None => {
            let full = dir
                .canonicalize()
                .with_context(|| format!("cannot resolve {}", dir.display()))?;
            match (full.parent(), full.file_name()) {
                (Some(p), Some(n)) => Ok((p.to_path_buf(), n.to_string_lossy().into_owned())),
                _ => bail!("{} cannot be an output directory", dir.display()),
            }
        }
    }
}

/// The lock file of output directory `dir`: `.<name>.lock` beside it.
pub fn lock_path(dir: &Path) -> Result<PathBuf> {
    let (parent, name) = parent_and_name(dir)?;
    Ok(parent.join(format!(".{name}.lock")))
}

impl DirLock {
    /// Lock output directory `dir` for this process, or fail with a one-line error naming the
    /// process that holds it; then clean up what a killed writer left (see the module
    /// documentation).
    pub fn acquire(dir: &Path) -> Result<DirLock> {
        let lock = DirLock::lock(dir)?;
        lock.recover()?;
        Ok(lock)
    }

    /// Lock output file `file` (a session's `--state` file, rewritten atomically after every
    /// line) for this process: the same lock as a directory's, `.<name>.lock` beside it, and
    /// the same one-line refusal naming the holder; a lock left by a killed process does not
    /// block. There is no clean-up: the file's directory is not the writer's alone.
    pub fn acquire_file(file: &Path) -> Result<DirLock> {
        DirLock::lock(file)
    }

    /// Take the lock of `dir` (a directory or a file), or fail naming its holder.
    fn lock(dir: &Path) -> Result<DirLock> {
        let path = lock_path(dir)?;
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .with_context(|| format!("cannot open the lock file {}", path.display()))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                bail!(
                    "{} is being written by {}; wait for it to finish or stop it (lock file {})",
                    dir.display(),
                    holder(&mut file),
                    path.display()
                );
            }
            Err(TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("cannot lock {}", path.display()));
            }
        }
        let command: Vec<String> = std::env::args().collect();
        let mut command = command.join(" ");
        if command.len() > 300 {
            let mut end = 300;
            while !command.is_char_boundary(end) {
                end -= 1;
            }
            command.truncate(end);
            command.push_str(" ...");
        }
        let command: String = command
            .chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect();
        let record = format!("process {} ({command})\n", std::process::id());
        file.set_len(0)
            .and_then(|()| file.rewind())
            .and_then(|()| file.write_all(record.as_bytes()))
            .and_then(|()| file.flush())
            .with_context(|| format!("cannot write the lock file {}", path.display()))?;
        Ok(DirLock {
            dir: dir.to_path_buf(),
            path,
            _file: file,
        })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Remove the temporaries of an interrupted writer; move back a directory an interrupted
    /// swap left aside.
    fn recover(&self) -> Result<()> {
        let (parent, name) = parent_and_name(&self.dir)?;
        let (new, old) = (format!(".{name}.new-"), format!(".{name}.old-"));
        let mut aside: Vec<PathBuf> = Vec::new();
        for entry in std::fs::read_dir(&parent)
            .with_context(|| format!("cannot read directory {}", parent.display()))?
            .flatten()
        {
            let file_name = entry.file_name().to_string_lossy().into_owned();
            if file_name.starts_with(&new) {
                remove(&entry.path())?;
            } else if file_name.starts_with(&old) {
                aside.push(entry.path());
            }
        }
        // A swap moves the old directory to `.<name>.old-*/<name>`.
        if !self.dir.exists()
            && let Some(moved) = aside.iter().map(|a| a.join(&name)).find(|m| m.is_dir())
        {
            std::fs::rename(&moved, &self.dir).with_context(|| {
                format!(
                    "cannot move {} back to {}",
                    moved.display(),
                    self.dir.display()
                )
            })?;
        }
        for path in aside {
            remove(&path)?;
        }
        for dir in [self.dir.clone(), self.dir.join("progress")] {
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for entry in entries.flatten() {
                if entry.file_name().to_string_lossy().starts_with(TEMP_PREFIX) {
                    remove(&entry.path())?;
                }
            }
        }
        Ok(())
    }
}

fn remove(path: &Path) -> Result<()> {
    let result = if path.is_dir() {
        std::fs::remove_dir_all(path)
    } else {
        std::fs::remove_file(path)
    };
    result.with_context(|| format!("cannot remove the stale {}", path.display()))
}

/// Who holds the lock of `file`, as its lock file says; the holder writes it right after
/// locking, so an empty file is read again for a moment.
fn holder(file: &mut File) -> String {
    for _ in 0..20 {
        let mut text = String::new();
        if file.rewind().is_ok() && file.read_to_string(&mut text).is_ok() {
            let line = text.lines().next().unwrap_or("").trim();
            if !line.is_empty() {
                return line.to_string();
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(25));
    }
    "another process".to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_writer_is_refused_with_a_one_line_error_naming_the_holder() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        let first = DirLock::acquire(&dir).unwrap();
        assert_eq!(
            first.path(),
            tmp.path().canonicalize().unwrap().join(".out.lock")
        );
        let e = format!("{:#}", DirLock::acquire(&dir).unwrap_err());
        assert!(!e.contains('\n'), "{e}");
        assert!(
            e.contains(&format!(
                "is being written by process {} (",
                std::process::id()
            )),
            "{e}"
        );
        // The same directory by another name is the same lock.
        let again = tmp.path().join("x/../out");
        std::fs::create_dir_all(tmp.path().join("x")).unwrap();
        assert!(DirLock::acquire(&again).is_err());
        drop(first);
        DirLock::acquire(&dir).unwrap();
    }

    #[test]
    fn a_lock_file_left_without_a_live_holder_does_not_block() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        // What a killed writer leaves: the file with its record, and no lock on it.
        std::fs::write(tmp.path().join(".out.lock"), "process 999999 (adl train)\n").unwrap();
        let lock = DirLock::acquire(&dir).unwrap();
        let record = std::fs::read_to_string(lock.path()).unwrap();
        assert_eq!(
            record.split(" (").next(),
            Some(format!("process {}", std::process::id()).as_str())
        );
    }

    #[test]
    fn stale_temporaries_are_removed_and_a_directory_left_aside_is_moved_back() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("model");
        // A swap killed between its two renames: no model, the old one aside, the new one
        // half written.
        std::fs::create_dir_all(tmp.path().join(".model.old-abc/model")).unwrap();
        std::fs::write(tmp.path().join(".model.old-abc/model/config.json"), "old").unwrap();
        std::fs::create_dir_all(tmp.path().join(".model.old-ghi")).unwrap();
        std::fs::create_dir_all(tmp.path().join(".model.new-def")).unwrap();
        drop(DirLock::acquire(&dir).unwrap());
        assert_eq!(
            std::fs::read_to_string(dir.join("config.json")).unwrap(),
            "old"
        );
        let left: Vec<String> = std::fs::read_dir(tmp.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        let mut left = left;
        left.sort();
        assert_eq!(left, [".model.lock", "model"]);
        // Temporaries of interrupted atomic writes, in the directory and its progress/.
        std::fs::create_dir_all(dir.join("progress")).unwrap();
        for p in ["a.json", "progress/iter-00001.json"] {
            std::fs::write(dir.join(p), "x").unwrap();
        }
        for p in [
            format!("{TEMP_PREFIX}1x"),
            format!("progress/{TEMP_PREFIX}2y"),
        ] {
            std::fs::write(dir.join(p), "half").unwrap();
        }
        drop(DirLock::acquire(&dir).unwrap());
        assert!(dir.join("a.json").is_file() && dir.join("progress/iter-00001.json").is_file());
        assert!(!dir.join(format!("{TEMP_PREFIX}1x")).exists());
        assert!(!dir.join(format!("progress/{TEMP_PREFIX}2y")).exists());
    }
}

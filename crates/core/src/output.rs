//! Atomic output files: every file implab writes (a run's trace, metrics,
//! plots and scenario copy, a sweep's summary and timing, re-drawn plots)
//! goes through [`write_with`]: it is written under a temporary name in the
//! same folder and renamed over its final name only once it is complete, so
//! a full disk or a crash never leaves a truncated output under a real name.
//!
//! A [`Staged`] set goes one step further for a folder of outputs that belong
//! together: nothing is renamed until every file is written, and if one
//! fails, none appears.

use std::path::{Path, PathBuf};

/// An output (or a file or folder beside it) that could not be written, read,
/// created or removed; every variant names the path.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// A folder stands where the output file goes.
    #[error("cannot write {}: a folder of that name is in the way", path.display())]
    InTheWay {
        /// The output file.
        path: PathBuf,
    },
    /// Something that is not a regular file (a device, a socket) stands there.
    #[error("cannot write {}: it is not a regular file", path.display())]
    NotAFile {
        /// The output file.
        path: PathBuf,
    },
    /// A file operation failed: `action` is what was being done (`creating`,
    /// `opening`, `reading`, `removing`, `writing`, …).
    #[error("{action} {}", path.display())]
    Io {
        /// What was being done, as the start of a sentence.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A writer failed to fill an output.
    #[error("writing {}", path.display())]
    Write {
        /// The output file.
        path: PathBuf,
        /// The writer's error.
        source: crate::BoxError,
    },
}

impl OutputError {
    /// A failed file operation on `path`, as `map_err` takes it:
    /// `fs::create_dir_all(d).map_err(OutputError::io("creating", d))`.
    pub fn io<'a>(
        action: &'static str,
        path: &'a Path,
    ) -> impl FnOnce(std::io::Error) -> Self + 'a {
        move |source| OutputError::Io {
            action,
            path: path.to_owned(),
            source,
        }
    }
}

/// The temporary sibling of `path` (a hidden name with the process id, so two
/// processes never share one).
#[must_use]
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // the extension is kept, so writers that look at it (PNG/SVG) still see it
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp{ext}", std::process::id()))
}

/// Refuses a destination that exists and is not a regular file (a folder
/// named like the output, a device).
fn check_target(path: &Path) -> Result<(), OutputError> {
    let path = path.to_owned();
    match std::fs::symlink_metadata(&path) {
        Ok(m) if m.is_dir() => Err(OutputError::InTheWay { path }),
        Ok(m) if !m.is_file() && !m.file_type().is_symlink() => Err(OutputError::NotAFile { path }),
        _ => Ok(()),
    }
}

/// Refuses, before anything is written, an output folder where one of
/// `names` is taken by something that is not a regular file (a folder in the way).
///
/// # Errors
/// The first such name.
pub fn check_targets(dir: &Path, names: &[&str]) -> Result<(), OutputError> {
    names.iter().try_for_each(|n| check_target(&dir.join(n)))
}

/// Files a failed run streamed into its folder, removed on drop unless
/// [`Streamed::keep`] is called: a failed run leaves nothing behind (the
/// whole folder if this run created it).
#[derive(Debug)]
pub struct Streamed {
    dir: PathBuf,
    created: bool,
    files: Vec<PathBuf>,
    keep: bool,
}

impl Streamed {
    /// Watches `files` (names in `dir`) of a run about to start.
    #[must_use]
    pub fn new(dir: &Path, files: &[&str]) -> Self {
        Streamed {
            dir: dir.to_path_buf(),
            created: !dir.exists(),
            files: files.iter().map(|f| dir.join(f)).collect(),
            keep: false,
        }
    }

    /// The run's outputs are complete: keep them.
    pub fn keep(mut self) {
        self.keep = true;
    }
}

impl Drop for Streamed {
    fn drop(&mut self) {
        if self.keep {
            return;
        }
        if self.created {
            let _ = std::fs::remove_dir_all(&self.dir);
            return;
        }
        for f in &self.files {
            let _ = std::fs::remove_file(f);
        }
    }
}

/// Writes `path` atomically: `write` fills the temporary sibling it is given
/// (see [`temp_path`]), which is then renamed over `path`; on any failure the
/// temporary is removed and `path` is left as it was.
///
/// # Errors
/// The writer's error or the rename's, naming `path`.
pub fn write_with<E: Into<crate::BoxError>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), OutputError> {
    check_target(path)?;
    let tmp = temp_path(path);
    let result = write(&tmp)
        .map_err(|e| OutputError::Write {
            path: path.to_owned(),
            source: e.into(),
        })
        .and_then(|()| std::fs::rename(&tmp, path).map_err(OutputError::io("writing", path)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `bytes` to `path` atomically.
///
/// # Errors
/// I/O errors naming `path`.
pub fn write_bytes(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), OutputError> {
    write_with(path, |tmp| std::fs::write(tmp, bytes.as_ref()))
}

/// A set of outputs of one folder that appear together or not at all.
#[derive(Debug)]
pub struct Staged {
    dir: PathBuf,
    created_dir: bool,
    files: Vec<(PathBuf, PathBuf)>,
    committed: bool,
}

impl Staged {
    /// Starts a set in `dir` (created if missing; removed again if the set
    /// fails and the folder was new and is empty).
    ///
    /// # Errors
    /// The folder cannot be created.
    pub fn new(dir: &Path) -> Result<Self, OutputError> {
        let created_dir = !dir.exists();
        std::fs::create_dir_all(dir).map_err(OutputError::io("creating", dir))?;
        // what killed writers left here goes first
        crate::stale::remove_stale_temps(dir);
        Ok(Staged {
            dir: dir.to_path_buf(),
            created_dir,
            files: Vec::new(),
            committed: false,
        })
    }

    /// The folder of the set.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes `name` under its temporary name; it appears at [`Staged::commit`].
    ///
    /// # Errors
    /// The writer's error, naming the file; a destination in the way.
    pub fn write<E: Into<crate::BoxError>>(
        &mut self,
        name: &str,
        write: impl FnOnce(&Path) -> Result<(), E>,
    ) -> Result<(), OutputError> {
        let path = self.dir.join(name);
        check_target(&path)?;
        let tmp = temp_path(&path);
        // registered first, so a failed writer's partial file is removed too
        self.files.push((tmp.clone(), path.clone()));
        write(&tmp).map_err(|e| OutputError::Write {
            path,
            source: e.into(),
        })
    }

    /// Takes the finished file `name` of the folder into the set: it moves
    /// under its temporary name now and reappears with the rest at
    /// [`Staged::commit`] (a streamed trace, so that a run killed while its
    /// other outputs are written leaves no trace without its metrics). The
    /// temporary path, where it can be read until then.
    ///
    /// # Errors
    /// The rename fails.
    pub fn adopt(&mut self, name: &str) -> Result<PathBuf, OutputError> {
        let path = self.dir.join(name);
        let tmp = temp_path(&path);
        std::fs::rename(&path, &tmp).map_err(OutputError::io("staging", &path))?;
        self.files.push((tmp.clone(), path));
        Ok(tmp)
    }

    /// Renames every staged file to its final name.
    ///
    /// # Errors
    /// A rename that fails (the remaining temporaries are removed).
    pub fn commit(mut self) -> Result<(), OutputError> {
        let files = std::mem::take(&mut self.files);
        for (k, (tmp, path)) in files.iter().enumerate() {
            if let Err(e) = std::fs::rename(tmp, path) {
                for (rest, _) in &files[k..] {
                    let _ = std::fs::remove_file(rest);
                }
                return Err(OutputError::io("writing", path)(e));
            }
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        for (tmp, _) in &self.files {
            let _ = std::fs::remove_file(tmp);
        }
        if !self.committed && self.created_dir {
            // only if empty: never removes anything but what the set created
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("implab-output-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_failed_set_leaves_nothing() {
        let d = dir("failed");
        let mut set = Staged::new(&d).unwrap();
        set.write("a.csv", |p| std::fs::write(p, "1")).unwrap();
        let e = set
            .write("b.csv", |_| Err(std::io::Error::other("disk full")))
            .unwrap_err();
        assert!(e.to_string().contains("b.csv"), "{e}");
        let cause = std::error::Error::source(&e).map(ToString::to_string);
        assert_eq!(cause.as_deref(), Some("disk full"));
        drop(set);
        assert!(!d.exists(), "the new folder stays behind");
    }

    #[test]
    fn a_folder_in_the_way_is_refused_before_writing() {
        let d = dir("blocked");
        std::fs::create_dir_all(d.join("trace.csv")).unwrap();
        let mut set = Staged::new(&d).unwrap();
        set.write("metrics.csv", |p| std::fs::write(p, "1"))
            .unwrap();
        let e = set
            .write("trace.csv", |_| Ok::<(), std::io::Error>(()))
            .unwrap_err();
        assert!(e.to_string().contains("folder"), "{e}");
        drop(set);
        let left: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
        assert_eq!(left.len(), 1, "only the blocking folder stays");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_committed_set_replaces_old_files() {
        let d = dir("commit");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("a.csv"), "old").unwrap();
        let mut set = Staged::new(&d).unwrap();
        set.write("a.csv", |p| std::fs::write(p, "new")).unwrap();
        assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "old");
        set.commit().unwrap();
        assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "new");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        write_bytes(&d.join("b.txt"), "x").unwrap();
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 2);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn an_adopted_file_is_away_until_the_commit_and_goes_with_a_failed_set() {
        let d = dir("adopt");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("trace.csv"), "rows").unwrap();
        let mut set = Staged::new(&d).unwrap();
        let tmp = set.adopt("trace.csv").unwrap();
        assert!(!d.join("trace.csv").exists());
        assert_eq!(std::fs::read_to_string(&tmp).unwrap(), "rows");
        set.write("metrics.csv", |p| std::fs::write(p, "m"))
            .unwrap();
        set.commit().unwrap();
        assert!(d.join("trace.csv").exists() && d.join("metrics.csv").exists());
        let mut set = Staged::new(&d).unwrap();
        set.adopt("trace.csv").unwrap();
        drop(set);
        assert!(!d.join("trace.csv").exists(), "a failed set keeps no part");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        std::fs::remove_dir_all(&d).unwrap();
    }
}

//! A lock file that keeps a second writer out of a sweep folder (or a shard's).
//!
//! The lock (`<dir>/lock`, JSON) names its holder: process id, host name,
//! start time, and on Linux the process's start in clock ticks since boot
//! (`/proc/<pid>/stat`), which tells a live holder from a new process that
//! reuses the id. It is created whole (written to a private file and
//! hard-linked into place, which fails if a lock exists) and removed when its
//! holder ends, even by an error.
//!
//! A lock left behind by a killed process is stale: on the same host, when
//! its process is gone (or the id now belongs to a process that started
//! later), the next writer takes it over and says so. A lock from another
//! host cannot be checked from here (the folder is on a shared filesystem);
//! it is refused, naming its holder, and `--break-lock` takes it over once
//! the user knows that holder is gone (for example its node died). A holder
//! that ran as a Slurm job (`SLURM_JOB_ID`) is checked through Slurm: the
//! lock is stale when that job is this very job (an earlier attempt of a
//! requeued task) or when `squeue` no longer shows it pending or running.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The lock file's name inside the folder it locks.
pub const FILE: &str = "lock";

/// Who holds a lock.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Holder {
    /// Process id.
    pub pid: u32,
    /// Host name.
    pub host: String,
    /// When it took the lock, seconds since 1970-01-01 UTC.
    pub started_unix_s: u64,
    /// The process's start, clock ticks after boot (Linux), to tell a reused id.
    pub proc_start_ticks: Option<u64>,
    /// The Slurm job it ran in (`SLURM_JOB_ID`), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slurm_job: Option<String>,
}

impl std::fmt::Display for Holder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "pid {} on host {} since {}",
            self.pid,
            self.host,
            utc_text(self.started_unix_s)
        )?;
        match &self.slurm_job {
            Some(j) => write!(f, " (Slurm job {j})"),
            None => Ok(()),
        }
    }
}

/// A folder that cannot be locked.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// A live process holds the lock.
    #[error(
        "{path} is in use by {holder} (still running); wait for it or write into another folder"
    )]
    Held {
        /// The lock file.
        path: PathBuf,
        /// Its holder.
        holder: Holder,
    },
    /// Another host holds the lock; whether it still runs cannot be seen from here.
    #[error(
        "{path} is held by {holder}, another host, which cannot be checked from here; \
         if that process is gone (e.g. its node died), pass --break-lock to take the folder over"
    )]
    OtherHost {
        /// The lock file.
        path: PathBuf,
        /// Its holder.
        holder: Holder,
    },
    /// A lock file that does not say who holds it.
    #[error("{path} is a lock file that cannot be read ({why}); pass --break-lock to take the folder over")]
    Unreadable {
        /// The lock file.
        path: PathBuf,
        /// Why it cannot be read.
        why: String,
    },
    /// Creating or removing the lock failed.
    #[error("locking {path}: {source}")]
    Io {
        /// The lock file.
        path: PathBuf,
        /// The failure.
        source: std::io::Error,
    },
}

/// A held lock, released on drop.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
    holder: Holder,
    /// The stale holder this lock replaced, if any.
    pub took_over: Option<Holder>,
}

impl Lock {
    /// Locks `dir` (which must exist) for this process.
    ///
    /// A stale lock of this host is taken over; `break_lock` takes over any.
    ///
    /// # Errors
    /// A live holder, a holder on another host, an unreadable lock, or I/O.
    pub fn acquire(dir: &Path, break_lock: bool) -> Result<Lock, LockError> {
        let path = dir.join(FILE);
        let io = |source| LockError::Io {
            path: path.clone(),
            source,
        };
        let me = Holder::this_process();
        let text = serde_json::to_string_pretty(&me).expect("a holder serialises") + "\n";
        let tmp = dir.join(format!(".{FILE}.{}", me.pid));
        std::fs::write(&tmp, &text).map_err(io)?;
        let mut took_over = None;
        let result = loop {
            match std::fs::hard_link(&tmp, &path) {
                Ok(()) => break Ok(()),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => break Err(io(e)),
            }
            let found = std::fs::read_to_string(&path);
            let found = match found {
                Ok(t) => t,
                // released between our attempt and the read: try again
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(e) => break Err(io(e)),
            };
            let holder = serde_json::from_str::<Holder>(&found);
            let stale = match (&holder, break_lock) {
                (_, true) => true,
                (Ok(h), false) if h.host != me.host && !h.slurm_job_gone(&me) => {
                    break Err(LockError::OtherHost {
                        path: path.clone(),
                        holder: h.clone(),
                    })
                }
                (Ok(h), false) if h.host != me.host => true,
                (Ok(h), false) if h.is_alive() => {
                    break Err(LockError::Held {
                        path: path.clone(),
                        holder: h.clone(),
                    })
                }
                (Ok(_), false) => true,
                (Err(e), false) => {
                    break Err(LockError::Unreadable {
                        path: path.clone(),
                        why: e.to_string(),
                    })
                }
            };
            if stale {
                // remove it only if it is still the one judged stale
                if std::fs::read_to_string(&path).is_ok_and(|t| t == found) {
                    match std::fs::remove_file(&path) {
                        Ok(()) => {}
                        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                        Err(e) => break Err(io(e)),
                    }
                }
                took_over = holder.ok().or(took_over);
            }
        };
        let _ = std::fs::remove_file(&tmp);
        result?;
        Ok(Lock {
            path,
            holder: me,
            took_over,
        })
    }

    /// The lock file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        // only our own lock: a --break-lock elsewhere may have replaced it
        let ours = std::fs::read_to_string(&self.path)
            .ok()
            .and_then(|t| serde_json::from_str::<Holder>(&t).ok())
            .is_some_and(|h| h == self.holder);
        if ours {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

impl Holder {
    /// This process, now.
    #[must_use]
    pub fn this_process() -> Holder {
        let pid = std::process::id();
        Holder {
            pid,
            host: host_name(),
            started_unix_s: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
            proc_start_ticks: proc_start_ticks(pid),
            slurm_job: std::env::var("SLURM_JOB_ID").ok().filter(|j| !j.is_empty()),
        }
    }

    /// Whether this holder's Slurm job has ended: it is `me`'s own job (an
    /// earlier attempt of a requeued job; Slurm runs one at a time), or
    /// `squeue` no longer shows it pending or running. False when the holder
    /// ran outside Slurm or `squeue` cannot tell.
    #[must_use]
    pub fn slurm_job_gone(&self, me: &Holder) -> bool {
        let Some(job) = &self.slurm_job else {
            return false;
        };
        if me.slurm_job.as_ref() == Some(job) {
            return true;
        }
        let out = std::process::Command::new("squeue")
            .args(["--noheader", "--format=%T", "--jobs", job])
            .stdin(std::process::Stdio::null())
            .output();
        match out {
            Ok(o) if o.status.success() => {
                let live = [
                    "PENDING",
                    "RUNNING",
                    "SUSPENDED",
                    "COMPLETING",
                    "CONFIGURING",
                    "RESIZING",
                    "REQUEUED",
                    "REQUEUE_HOLD",
                    "REQUEUE_FED",
                    "SIGNALING",
                    "STAGE_OUT",
                    "STOPPED",
                ];
                !String::from_utf8_lossy(&o.stdout)
                    .split_whitespace()
                    .any(|state| live.contains(&state))
            }
            Ok(o) => String::from_utf8_lossy(&o.stderr).contains("Invalid job id"),
            Err(_) => false,
        }
    }

    /// Whether this holder (of this host) still runs: its process exists and,
    /// where the start ticks are known, started when the holder did. Without
    /// `/proc` a holder is taken to be alive.
    #[must_use]
    pub fn is_alive(&self) -> bool {
        if !Path::new("/proc/self").exists() {
            return true;
        }
        match (proc_start_ticks(self.pid), self.proc_start_ticks) {
            (None, _) => false,
            (Some(now), Some(then)) => now == then,
            (Some(_), None) => true,
        }
    }
}

/// This machine's host name (`/proc/sys/kernel/hostname`, else `HOSTNAME`,
/// else `/etc/hostname`).
#[must_use]
pub fn host_name() -> String {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .filter_map(|p| std::fs::read_to_string(p).ok())
        .map(|t| t.trim().to_string())
        .chain(std::env::var("HOSTNAME").ok())
        .find(|h| !h.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// Field 22 of `/proc/<pid>/stat`: the process's start after boot, in clock ticks.
fn proc_start_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // the command name (field 2) is in parentheses and may hold spaces
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(19)?.parse().ok()
}

/// `YYYY-MM-DDTHH:MM:SSZ` for seconds since 1970-01-01 UTC.
#[must_use]
pub fn utc_text(unix_s: u64) -> String {
    let (days, secs) = (unix_s / 86_400, unix_s % 86_400);
    // civil date from days since the epoch (Howard Hinnant's algorithm)
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        secs % 3600 / 60,
        secs % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("implab-lock-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn utc_text_of_known_instants() {
        assert_eq!(utc_text(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc_text(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc_text(1_798_761_599), "2026-12-31T23:59:59Z");
    }

    #[test]
    fn this_process_is_alive_and_a_reused_pid_is_not() {
        let me = Holder::this_process();
        assert!(me.is_alive());
        if me.proc_start_ticks.is_some() {
            let reused = Holder {
                proc_start_ticks: me.proc_start_ticks.map(|t| t + 1),
                ..me.clone()
            };
            assert!(!reused.is_alive());
        }
    }

    #[test]
    fn a_second_lock_is_refused_and_released_on_drop() {
        let d = dir("second");
        let first = Lock::acquire(&d, false).unwrap();
        assert!(first.took_over.is_none());
        let e = Lock::acquire(&d, false).unwrap_err();
        assert!(matches!(e, LockError::Held { .. }), "{e}");
        assert!(e
            .to_string()
            .contains(&format!("pid {}", std::process::id())));
        drop(first);
        assert!(!d.join(FILE).exists());
        drop(Lock::acquire(&d, false).unwrap());
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn stale_other_host_and_unreadable_locks() {
        let d = dir("stale");
        let write = |h: &Holder| {
            std::fs::write(d.join(FILE), serde_json::to_string(h).unwrap()).unwrap();
        };
        // a process of this host that has ended (a reused id counts as ended)
        let me = Holder::this_process();
        let dead = Holder {
            proc_start_ticks: Some(me.proc_start_ticks.unwrap_or(0) + 1),
            ..me.clone()
        };
        write(&dead);
        let lock = Lock::acquire(&d, false).unwrap();
        assert_eq!(lock.took_over.as_ref(), Some(&dead));
        drop(lock);
        // another host: refused, unless broken
        let far = Holder {
            host: format!("{}-elsewhere", me.host),
            slurm_job: None,
            ..me.clone()
        };
        write(&far);
        let e = Lock::acquire(&d, false).unwrap_err();
        assert!(e.to_string().contains("--break-lock"), "{e}");
        assert!(Lock::acquire(&d, true).is_ok());
        // an earlier attempt of this very Slurm job (requeued onto another node)
        let mine = Holder {
            slurm_job: Some("4242".into()),
            ..me.clone()
        };
        let requeued = Holder {
            host: far.host.clone(),
            ..mine.clone()
        };
        assert!(requeued.slurm_job_gone(&mine));
        assert!(!far.slurm_job_gone(&mine));
        std::fs::write(d.join(FILE), "garbage").unwrap();
        assert!(matches!(
            Lock::acquire(&d, false),
            Err(LockError::Unreadable { .. })
        ));
        std::fs::remove_dir_all(&d).ok();
    }
}

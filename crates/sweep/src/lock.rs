//! A lock file that keeps a second writer out of a sweep folder (or a shard's).
//!
//! The lock (`<dir>/lock`, JSON) names its holder: process id, host name,
//! start time, and on Linux the process's start in clock ticks since boot
//! (`/proc/<pid>/stat`), which tells a live holder from a new process that
//! reuses the id. It is created whole (written to a private file and
//! hard-linked into place, which fails if a lock exists) and removed when its
//! holder ends, even by an error. While it lives, its holder refreshes the
//! file's modification time every [`Liveness::heartbeat_s`] (a heartbeat,
//! from a thread of its own), so a holder that stopped (killed, its node
//! dead, its pod deleted) leaves a lock whose time stands still.
//!
//! A lock left behind by a killed process is stale, and the next writer takes
//! it over and says so:
//! - on the same host, when its process is gone (or the id now belongs to a
//!   process that started later);
//! - on another host (the folder is on a shared filesystem), when its
//!   heartbeat is older than the staleness timeout ([`Liveness::stale_after_s`],
//!   [`STALE_AFTER_S`] unless `IMPLAB_LOCK_STALE_S` says otherwise, and never
//!   less than three of the holder's heartbeats). A lock of another host with
//!   a fresh heartbeat is refused, naming its holder and the heartbeat's age;
//!   `--break-lock` takes it over at once when the user knows it is gone.
//!
//! A holder that ran as a Slurm job (`SLURM_JOB_ID`) is checked through
//! Slurm first where it can be: the lock is stale when that job is this very
//! job (an earlier attempt of a requeued task) or when `squeue` no longer
//! shows it pending or running; a job `squeue` shows running holds it. Where
//! `squeue` is missing (a container image without Slurm's tools) or cannot
//! tell, the heartbeat decides. A lock written without a heartbeat (by an
//! older implab) on another host cannot be judged and is refused.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The lock file's name inside the folder it locks.
pub const FILE: &str = "lock";

/// How often a holder refreshes its lock's modification time, s.
pub const HEARTBEAT_S: f64 = 30.0;

/// After how long without a heartbeat a lock of another host is stale, s
/// (ten heartbeats: a filesystem that delays attributes by a minute, or
/// clocks of the nodes a minute apart, do not make a live lock look stale).
pub const STALE_AFTER_S: f64 = 300.0;

/// How a lock's liveness is judged, and how its holder keeps it alive.
#[derive(Debug, Clone, PartialEq)]
pub struct Liveness {
    /// The holder's heartbeat period, s.
    pub heartbeat_s: f64,
    /// A lock of another host whose heartbeat is older than this is stale, s.
    pub stale_after_s: f64,
    /// The program asked whether a holder's Slurm job still runs (none: ask
    /// no one, the heartbeat decides).
    pub squeue: Option<String>,
}

impl Liveness {
    /// The defaults: [`STALE_AFTER_S`] (or `IMPLAB_LOCK_STALE_S`, s), a
    /// heartbeat a tenth of it (at most [`HEARTBEAT_S`]), `squeue` on the `PATH`.
    #[must_use]
    pub fn from_env() -> Liveness {
        let stale = std::env::var("IMPLAB_LOCK_STALE_S")
            .ok()
            .and_then(|v| v.trim().parse::<f64>().ok())
            .filter(|v| v.is_finite() && *v > 0.0)
            .unwrap_or(STALE_AFTER_S);
        Liveness {
            heartbeat_s: (stale / 10.0).min(HEARTBEAT_S),
            stale_after_s: stale,
            squeue: Some("squeue".into()),
        }
    }
}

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
    /// How often it refreshes the lock file's modification time, ms (none: a
    /// lock of an implab without heartbeats).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heartbeat_ms: Option<u64>,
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
    /// Another host holds the lock and it looks alive (its Slurm job runs,
    /// or its heartbeat is fresh), or it cannot be judged.
    #[error(
        "{path} is held by {holder}, another host: {why}; \
         if that process is gone (e.g. its node died), pass --break-lock to take the folder over"
    )]
    OtherHost {
        /// The lock file.
        path: PathBuf,
        /// Its holder.
        holder: Box<Holder>,
        /// Why it is taken to be alive.
        why: String,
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

/// A held lock, released on drop (its heartbeat stopped first).
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
    holder: Holder,
    /// The stale holder this lock replaced, if any.
    pub took_over: Option<Holder>,
    heartbeat: Option<Heartbeat>,
}

/// The thread that refreshes a held lock's modification time.
#[derive(Debug)]
struct Heartbeat {
    stop: std::sync::mpsc::Sender<()>,
    thread: std::thread::JoinHandle<()>,
}

impl Heartbeat {
    fn start(path: PathBuf, period_s: f64) -> Option<Heartbeat> {
        let (stop, stopped) = std::sync::mpsc::channel::<()>();
        let period = std::time::Duration::from_secs_f64(period_s.max(0.01));
        let thread = std::thread::Builder::new()
            .name("implab-lock-heartbeat".into())
            .spawn(move || {
                // until the lock is dropped (a message, or the sender gone)
                while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                    stopped.recv_timeout(period)
                {
                    // a failed refresh is retried at the next beat; a lock
                    // removed by --break-lock elsewhere is not recreated
                    if let Ok(f) = std::fs::OpenOptions::new().append(true).open(&path) {
                        let _ = f.set_modified(std::time::SystemTime::now());
                    }
                }
            })
            .ok()?;
        Some(Heartbeat { stop, thread })
    }
}

/// Why a lock found in place is stale, or why it is not.
enum Judged {
    Stale,
    Held(LockError),
}

impl Lock {
    /// Locks `dir` (which must exist) for this process, judging a lock in
    /// place with [`Liveness::from_env`].
    ///
    /// A stale lock is taken over; `break_lock` takes over any.
    ///
    /// # Errors
    /// A live holder, a holder on another host that looks alive, an
    /// unreadable lock, or I/O.
    pub fn acquire(dir: &Path, break_lock: bool) -> Result<Lock, LockError> {
        Lock::acquire_with(dir, break_lock, &Liveness::from_env())
    }

    /// [`Lock::acquire`] with the given liveness rules.
    ///
    /// # Errors
    /// As [`Lock::acquire`].
    pub fn acquire_with(dir: &Path, break_lock: bool, live: &Liveness) -> Result<Lock, LockError> {
        let path = dir.join(FILE);
        let io = |source| LockError::Io {
            path: path.clone(),
            source,
        };
        let me = Holder {
            heartbeat_ms: Some((live.heartbeat_s * 1e3).round() as u64),
            ..Holder::this_process()
        };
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
            let judged = match (&holder, break_lock) {
                (_, true) => Judged::Stale,
                (Ok(h), false) => h.judge(&me, &path, live),
                (Err(e), false) => Judged::Held(LockError::Unreadable {
                    path: path.clone(),
                    why: e.to_string(),
                }),
            };
            if let Judged::Held(e) = judged {
                break Err(e);
            }
            // stale: remove it only if it is still the one judged stale
            if std::fs::read_to_string(&path).is_ok_and(|t| t == found) {
                match std::fs::remove_file(&path) {
                    Ok(()) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(e) => break Err(io(e)),
                }
            }
            took_over = holder.ok().or(took_over);
        };
        let _ = std::fs::remove_file(&tmp);
        result?;
        let heartbeat = Heartbeat::start(path.clone(), live.heartbeat_s);
        Ok(Lock {
            path,
            holder: me,
            took_over,
            heartbeat,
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
        if let Some(h) = self.heartbeat.take() {
            let _ = h.stop.send(());
            let _ = h.thread.join();
        }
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
            heartbeat_ms: None,
        }
    }

    /// Whether the lock at `path` that this holder wrote is stale for `me`.
    fn judge(&self, me: &Holder, path: &Path, live: &Liveness) -> Judged {
        let held = |why: String| {
            Judged::Held(LockError::OtherHost {
                path: path.to_owned(),
                holder: Box::new(self.clone()),
                why,
            })
        };
        if self.host == me.host {
            return if self.is_alive() {
                Judged::Held(LockError::Held {
                    path: path.to_owned(),
                    holder: self.clone(),
                })
            } else {
                Judged::Stale
            };
        }
        match self.slurm_state(me, live.squeue.as_deref()) {
            Some(false) => return Judged::Stale,
            Some(true) => {
                return held(format!(
                    "its Slurm job {} still runs (squeue)",
                    self.slurm_job.as_deref().unwrap_or("?")
                ))
            }
            None => {}
        }
        let Some(beat) = self.heartbeat_ms.map(|ms| ms as f64 * 1e-3) else {
            return held(
                "it keeps no heartbeat (an older implab), so whether it still runs \
                 cannot be checked from here"
                    .into(),
            );
        };
        let timeout = live.stale_after_s.max(3.0 * beat);
        match heartbeat_age_s(path) {
            Some(age) if age > timeout => Judged::Stale,
            Some(age) => held(format!(
                "its heartbeat is {age:.0} s old (a lock of another host is stale after \
                 {timeout:.0} s without one, IMPLAB_LOCK_STALE_S)"
            )),
            None => held("its heartbeat cannot be read".into()),
        }
    }

    /// Whether this holder's Slurm job has ended: it is `me`'s own job (an
    /// earlier attempt of a requeued job; Slurm runs one at a time), or
    /// `squeue` no longer shows it pending or running. False when the holder
    /// ran outside Slurm or `squeue` cannot tell.
    #[must_use]
    pub fn slurm_job_gone(&self, me: &Holder) -> bool {
        self.slurm_state(me, Some("squeue")) == Some(false)
    }

    /// Whether this holder's Slurm job still runs: `Some(false)` when it is
    /// `me`'s own job or `squeue` (the program `squeue`) no longer shows it
    /// pending or running, `Some(true)` when `squeue` shows it so, `None`
    /// when it ran outside Slurm, there is no `squeue` or it cannot tell.
    fn slurm_state(&self, me: &Holder, squeue: Option<&str>) -> Option<bool> {
        let job = self.slurm_job.as_ref()?;
        if me.slurm_job.as_ref() == Some(job) {
            return Some(false);
        }
        let out = std::process::Command::new(squeue?)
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
                Some(
                    String::from_utf8_lossy(&o.stdout)
                        .split_whitespace()
                        .any(|state| live.contains(&state)),
                )
            }
            Ok(o) if String::from_utf8_lossy(&o.stderr).contains("Invalid job id") => Some(false),
            _ => None,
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

/// How long ago the lock file at `path` was last refreshed, s (0 for a
/// modification time ahead of this machine's clock).
fn heartbeat_age_s(path: &Path) -> Option<f64> {
    let modified = std::fs::metadata(path).ok()?.modified().ok()?;
    Some(
        std::time::SystemTime::now()
            .duration_since(modified)
            .map_or(0.0, |d| d.as_secs_f64()),
    )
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

    /// Rules for a test: a fast heartbeat, a short timeout, and `squeue`.
    fn quick(squeue: Option<&Path>) -> Liveness {
        Liveness {
            heartbeat_s: 0.05,
            stale_after_s: 1.0,
            squeue: squeue.map(|p| p.display().to_string()),
        }
    }

    /// A lock of another host, in a Slurm job that is not this one, with a
    /// heartbeat, written into `d` with its modification time `age_s` ago.
    fn far_lock(d: &Path, age_s: u64) -> Holder {
        let me = Holder::this_process();
        let far = Holder {
            host: format!("{}-elsewhere", me.host),
            slurm_job: Some("4242".into()),
            heartbeat_ms: Some(50),
            ..me
        };
        std::fs::write(d.join(FILE), serde_json::to_string(&far).unwrap()).unwrap();
        let then = std::time::SystemTime::now() - std::time::Duration::from_secs(age_s);
        let f = std::fs::OpenOptions::new()
            .append(true)
            .open(d.join(FILE))
            .unwrap();
        f.set_modified(then).unwrap();
        far
    }

    #[test]
    fn without_squeue_a_lock_of_another_host_is_stale_once_its_heartbeat_stops() {
        let d = dir("heartbeat");
        let none = quick(Some(Path::new("/nonexistent/squeue")));
        // fresh: refused, saying how old its heartbeat is and when it goes stale
        far_lock(&d, 0);
        let e = Lock::acquire_with(&d, false, &none).unwrap_err();
        assert!(matches!(e, LockError::OtherHost { .. }), "{e}");
        assert!(
            e.to_string().contains("heartbeat is 0 s old") && e.to_string().contains("after 1 s"),
            "{e}"
        );
        // no squeue asked at all: the same
        assert!(Lock::acquire_with(&d, false, &quick(None)).is_err());
        // its heartbeat stopped ten seconds ago: taken over
        let far = far_lock(&d, 10);
        let lock = Lock::acquire_with(&d, false, &none).unwrap();
        assert_eq!(lock.took_over.as_ref(), Some(&far));
        drop(lock);
        assert!(!d.join(FILE).exists());
        // never faster than three of the holder's own heartbeats
        let slow = Holder {
            heartbeat_ms: Some(60_000),
            ..far
        };
        std::fs::write(d.join(FILE), serde_json::to_string(&slow).unwrap()).unwrap();
        let f = std::fs::OpenOptions::new()
            .append(true)
            .open(d.join(FILE))
            .unwrap();
        f.set_modified(std::time::SystemTime::now() - std::time::Duration::from_secs(10))
            .unwrap();
        let e = Lock::acquire_with(&d, false, &none).unwrap_err();
        assert!(e.to_string().contains("after 180 s"), "{e}");
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn squeue_where_present_decides_before_the_heartbeat() {
        let d = dir("squeue");
        let fake = |name: &str, body: &str| {
            let p = d.join(name);
            std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
            let mut perm = std::fs::metadata(&p).unwrap().permissions();
            std::os::unix::fs::PermissionsExt::set_mode(&mut perm, 0o755);
            std::fs::set_permissions(&p, perm).unwrap();
            p
        };
        let running = fake("squeue-running", "echo RUNNING");
        let ended = fake("squeue-ended", "exit 0");
        // the job still runs: held, however old the heartbeat
        far_lock(&d, 3600);
        let e = Lock::acquire_with(&d, false, &quick(Some(&running))).unwrap_err();
        assert!(e.to_string().contains("Slurm job 4242 still runs"), "{e}");
        // the job has ended: stale, however fresh the heartbeat
        far_lock(&d, 0);
        assert!(Lock::acquire_with(&d, false, &quick(Some(&ended))).is_ok());
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn a_held_lock_keeps_its_heartbeat_until_it_is_dropped() {
        let d = dir("beating");
        let live = quick(None);
        let lock = Lock::acquire_with(&d, false, &live).unwrap();
        let set_old = || {
            let f = std::fs::OpenOptions::new()
                .append(true)
                .open(d.join(FILE))
                .unwrap();
            f.set_modified(std::time::SystemTime::now() - std::time::Duration::from_secs(3600))
                .unwrap();
        };
        set_old();
        assert!(heartbeat_age_s(&d.join(FILE)).unwrap() > 3000.0);
        std::thread::sleep(std::time::Duration::from_millis(400));
        let age = heartbeat_age_s(&d.join(FILE)).unwrap();
        assert!(
            age < 1.0,
            "the holder did not refresh its lock: {age} s old"
        );
        assert_eq!(
            serde_json::from_str::<Holder>(&std::fs::read_to_string(d.join(FILE)).unwrap())
                .unwrap()
                .heartbeat_ms,
            Some(50)
        );
        drop(lock);
        assert!(!d.join(FILE).exists());
        std::fs::remove_dir_all(&d).ok();
    }
}

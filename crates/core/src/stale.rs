//! Temporary files of killed writers, removed by the next writer.
//!
//! Every output is written under a temporary sibling
//! ([`crate::output::temp_path`]: `.<name>.<pid>.tmp[.ext]`) and renamed
//! when complete; a process killed mid-write (SIGKILL, an out-of-memory
//! kill, a node lost) leaves its temporary behind. The next run, sweep or
//! plot into the folder removes the temporaries whose process is gone;
//! those of a live process (another writer of the same host) stay.

use std::path::{Path, PathBuf};

/// The process id in a temporary's name, if `name` is one.
#[must_use]
pub fn temp_owner(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    let (before, _) = rest.split_once(".tmp")?;
    let (stem, pid) = before.rsplit_once('.')?;
    if stem.is_empty() {
        return None;
    }
    pid.parse().ok()
}

/// Whether process `pid` is alive on this host.
fn alive(pid: u32) -> bool {
    pid == std::process::id() || Path::new("/proc").join(pid.to_string()).exists()
}

/// Removes the temporaries in `dir` (not below it) whose writer is gone;
/// the paths removed. A folder that cannot be read removes nothing.
pub fn remove_stale_temps(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut removed = Vec::new();
    for e in entries.filter_map(Result::ok) {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(temp_owner) else {
            continue;
        };
        let is_file = e.file_type().is_ok_and(|t| t.is_file());
        if is_file && !alive(pid) && std::fs::remove_file(e.path()).is_ok() {
            removed.push(e.path());
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_temporaries_name_an_owner() {
        for (name, owner) in [
            (".trace.csv.123.tmp", Some(123)),
            (".force.png.77.tmp.png", Some(77)),
            (".summary.csv.9.tmp.csv", Some(9)),
            ("trace.csv", None),
            (".hidden", None),
            (".x.notapid.tmp", None),
            ("..5.tmp", None),
            (".lock", None),
        ] {
            assert_eq!(temp_owner(name), owner, "{name}");
        }
    }

    #[test]
    fn a_dead_writers_temporary_goes_and_a_live_ones_stays() {
        let d = std::env::temp_dir().join(format!("implab-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        // the highest pid Linux hands out is below 2^22
        let dead = d.join(".metrics.csv.4999999.tmp.csv");
        let mine = crate::output::temp_path(&d.join("trace.csv"));
        let keep = d.join("trace.csv");
        for f in [&dead, &mine, &keep] {
            std::fs::write(f, "x").unwrap();
        }
        assert_eq!(remove_stale_temps(&d), vec![dead.clone()]);
        assert!(!dead.exists() && mine.exists() && keep.exists());
        std::fs::remove_dir_all(&d).unwrap();
    }
}

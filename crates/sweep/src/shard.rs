//! Shards: one sweep split over machines.
//!
//! The contract, the same for `--shard K/N`, Slurm job arrays and Kubernetes
//! Indexed Jobs: shards are numbered `0..N` (0-based) and run `i` of the
//! expansion belongs to shard `i mod N`. Neighbouring runs (the seeds of one
//! grid point, then the next grid point) go to different shards, so shards
//! get similar mixes of cheap and expensive runs. Run ids and seeds are those
//! of the unsharded sweep, whatever `N`, so the shards' rows are the rows the
//! single-machine sweep would have written.
//!
//! Shard `K` of `N` writes into `<out>/shard_K_of_N/`.

use serde::{Deserialize, Serialize};

/// Environment variable giving the number of shards to `--shard env`.
pub const COUNT_VAR: &str = "IMPLAB_SHARD_COUNT";

/// One shard of a sweep: index `index` (0-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based index, below `count`.
    pub index: usize,
    /// Number of shards (at least 1).
    pub count: usize,
}

/// A shard that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// `--shard` text that is neither `K/N` nor `env`.
    #[error("--shard `{0}`: expected K/N (0 <= K < N, K 0-based) or `env`")]
    Syntax(String),
    /// An index not below the count.
    #[error("shard {index}/{count}: the index is 0-based and must be below the count")]
    OutOfRange {
        /// The index asked for.
        index: usize,
        /// The count asked for.
        count: usize,
    },
    /// `--shard env` without the variables it needs, or with bad ones.
    #[error("--shard env: {0}")]
    Env(String),
}

impl Shard {
    /// A checked shard.
    ///
    /// # Errors
    /// A zero count or an index not below it.
    pub fn new(index: usize, count: usize) -> Result<Self, ShardError> {
        if count == 0 || index >= count {
            return Err(ShardError::OutOfRange { index, count });
        }
        Ok(Shard { index, count })
    }

    /// Parses `K/N`.
    ///
    /// # Errors
    /// Text that is not two integers with a valid index.
    pub fn parse(text: &str) -> Result<Self, ShardError> {
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| ShardError::Syntax(text.into()))?;
        let num = |s: &str| {
            s.trim()
                .parse::<usize>()
                .map_err(|_| ShardError::Syntax(text.into()))
        };
        Self::new(num(k)?, num(n)?)
    }

    /// The shard of this task of a Slurm job array or a Kubernetes Indexed Job.
    ///
    /// - `JOB_COMPLETION_INDEX` (Kubernetes, 0-based) is the index; the count
    ///   is `count` (`--shard-count`) or [`COUNT_VAR`], as the Job should set
    ///   it to its `completions`.
    /// - `SLURM_ARRAY_TASK_ID` with a count given (`--shard-count` or
    ///   [`COUNT_VAR`]): the task id is the 0-based index, so an array
    ///   `--array=0-(N-1)` and a resubmission of some of its ids
    ///   (`--array=3,7`) name the same shards.
    /// - `SLURM_ARRAY_TASK_ID` alone: the index is `SLURM_ARRAY_TASK_ID -
    ///   SLURM_ARRAY_TASK_MIN` and the count `SLURM_ARRAY_TASK_COUNT`, so
    ///   `--array=0-7` and `--array=1-8` both give shards 0..8; the array
    ///   must then be one range with step 1.
    ///
    /// `var` looks a variable up (the process environment in the CLI).
    ///
    /// # Errors
    /// Missing or malformed variables, naming them.
    pub fn from_env(
        var: impl Fn(&str) -> Option<String>,
        count: Option<usize>,
    ) -> Result<Self, ShardError> {
        let num = |name: &str| -> Result<Option<usize>, ShardError> {
            match var(name) {
                None => Ok(None),
                Some(v) if v.trim().is_empty() => Ok(None),
                Some(v) => v.trim().parse::<usize>().map(Some).map_err(|_| {
                    ShardError::Env(format!("{name} = `{v}` is not a non-negative integer"))
                }),
            }
        };
        let count = match count {
            Some(n) => Some(n),
            None => num(COUNT_VAR)?,
        };
        let checked = |index: usize, count: usize, how: String| {
            Self::new(index, count).map_err(|_| {
                ShardError::Env(format!(
                    "{how} gives shard {index} of {count}; the index must be below the count"
                ))
            })
        };
        if let Some(index) = num("JOB_COMPLETION_INDEX")? {
            let n = count.ok_or_else(|| {
                ShardError::Env(format!(
                    "JOB_COMPLETION_INDEX = {index} is set but not the number of shards: \
                     set {COUNT_VAR} to the Job's `completions` or pass --shard-count"
                ))
            })?;
            return checked(index, n, "JOB_COMPLETION_INDEX".into());
        }
        let Some(id) = num("SLURM_ARRAY_TASK_ID")? else {
            return Err(ShardError::Env(
                "neither SLURM_ARRAY_TASK_ID (a Slurm job array) nor JOB_COMPLETION_INDEX \
                 (a Kubernetes Indexed Job) is set; pass --shard K/N"
                    .into(),
            ));
        };
        if let Some(n) = count {
            return checked(id, n, format!("SLURM_ARRAY_TASK_ID = {id} with {n} shards"));
        }
        let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let n = num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
            ShardError::Env(format!(
                "SLURM_ARRAY_TASK_ID is set but not SLURM_ARRAY_TASK_COUNT; \
                 set {COUNT_VAR} or pass --shard-count"
            ))
        })?;
        if let Some(step) = num("SLURM_ARRAY_TASK_STEP")? {
            if step != 1 {
                return Err(ShardError::Env(format!(
                    "the array has step {step}; use a step of 1 or set {COUNT_VAR} \
                     (the task ids are then the shard indices)"
                )));
            }
        }
        if let Some(max) = num("SLURM_ARRAY_TASK_MAX")? {
            if max + 1 != min + n {
                return Err(ShardError::Env(format!(
                    "the array ({n} tasks from {min} to {max}) is not one range, as a \
                     resubmission of some shards is; set {COUNT_VAR} to the number of \
                     shards (the task ids are then the shard indices)"
                )));
            }
        }
        let index = id.checked_sub(min).ok_or_else(|| {
            ShardError::Env(format!(
                "SLURM_ARRAY_TASK_ID = {id} is below SLURM_ARRAY_TASK_MIN = {min}"
            ))
        })?;
        checked(
            index,
            n,
            format!("SLURM_ARRAY_TASK_ID = {id} - SLURM_ARRAY_TASK_MIN = {min}"),
        )
    }

    /// Whether run `index` of the expansion belongs to this shard.
    #[must_use]
    pub fn contains(&self, index: usize) -> bool {
        index % self.count == self.index
    }

    /// The shard's folder inside the sweep's output folder.
    #[must_use]
    pub fn dir_name(&self) -> String {
        format!("shard_{}_of_{}", self.index, self.count)
    }

    /// The shard a folder name such as `shard_3_of_8` stands for.
    #[must_use]
    pub fn from_dir_name(name: &str) -> Option<Self> {
        let rest = name.strip_prefix("shard_")?;
        let (k, n) = rest.split_once("_of_")?;
        Self::new(k.parse().ok()?, n.parse().ok()?).ok()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| {
            vars.iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn parses_k_of_n_and_refuses_bad_ones() {
        assert_eq!(Shard::parse("2/8").unwrap(), Shard { index: 2, count: 8 });
        for bad in ["8/8", "1/0", "a/3", "3", "-1/3", "1/2/3"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn assignment_is_index_mod_count_and_covers_every_run_once() {
        let n = 3;
        for i in 0..20 {
            let owners: Vec<usize> = (0..n)
                .filter(|&k| Shard::new(k, n).unwrap().contains(i))
                .collect();
            assert_eq!(owners, vec![i % n]);
        }
    }

    #[test]
    fn folder_names_round_trip() {
        let s = Shard::new(3, 8).unwrap();
        assert_eq!(s.dir_name(), "shard_3_of_8");
        assert_eq!(Shard::from_dir_name("shard_3_of_8"), Some(s));
        assert_eq!(Shard::from_dir_name("shard_8_of_8"), None);
        assert_eq!(Shard::from_dir_name("run_00003"), None);
    }

    #[test]
    fn slurm_arrays_from_zero_or_one_give_the_same_shards() {
        let zero = [
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "7"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
            ("SLURM_ARRAY_TASK_STEP", "1"),
        ];
        let one = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "8"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ];
        let want = Shard::new(3, 8).unwrap();
        assert_eq!(Shard::from_env(env(&zero), None).unwrap(), want);
        assert_eq!(Shard::from_env(env(&one), None).unwrap(), want);
    }

    #[test]
    fn a_resubmitted_slurm_subset_needs_the_count_and_keeps_the_ids() {
        // sbatch --array=3,7 of an 8-shard sweep
        let subset = [
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_MIN", "3"),
            ("SLURM_ARRAY_TASK_MAX", "7"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
        ];
        let e = Shard::from_env(env(&subset), None).unwrap_err().to_string();
        assert!(e.contains(COUNT_VAR), "{e}");
        assert_eq!(
            Shard::from_env(env(&subset), Some(8)).unwrap(),
            Shard::new(7, 8).unwrap()
        );
        let mut with_var = subset.to_vec();
        with_var.push((COUNT_VAR, "8"));
        assert_eq!(
            Shard::from_env(env(&with_var), None).unwrap(),
            Shard::new(7, 8).unwrap()
        );
    }

    #[test]
    fn kubernetes_indexed_jobs_need_the_count() {
        let k8s = [("JOB_COMPLETION_INDEX", "5")];
        let e = Shard::from_env(env(&k8s), None).unwrap_err().to_string();
        assert!(e.contains(COUNT_VAR) && e.contains("completions"), "{e}");
        let with = [("JOB_COMPLETION_INDEX", "5"), (COUNT_VAR, "6")];
        assert_eq!(
            Shard::from_env(env(&with), None).unwrap(),
            Shard::new(5, 6).unwrap()
        );
        let over = [("JOB_COMPLETION_INDEX", "6"), (COUNT_VAR, "6")];
        assert!(Shard::from_env(env(&over), None).is_err());
    }

    #[test]
    fn no_environment_or_a_bad_value_is_an_error_naming_the_variable() {
        let e = Shard::from_env(env(&[]), None).unwrap_err().to_string();
        assert!(e.contains("SLURM_ARRAY_TASK_ID") && e.contains("JOB_COMPLETION_INDEX"));
        let bad = [
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        let e = Shard::from_env(env(&bad), None).unwrap_err().to_string();
        assert!(e.contains("SLURM_ARRAY_TASK_ID = `x`"), "{e}");
        let step = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ];
        assert!(Shard::from_env(env(&step), None).is_err());
    }
}

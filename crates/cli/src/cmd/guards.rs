//! Flags that would do nothing where they are given: refused with what
//! would make them count, before anything runs.

use anyhow::bail;

/// `--shard-count` counts the shards of `--shard env` only; with a `K/N`
/// shard (which says its count) or none it would be silently ignored.
///
/// # Errors
/// `--shard-count` without `--shard env`.
pub(super) fn shard_count_needs_env(
    shard: Option<&str>,
    count: Option<usize>,
) -> anyhow::Result<()> {
    match (shard, count) {
        (Some("env"), _) | (_, None) => Ok(()),
        (Some(k_of_n), Some(n)) => bail!(
            "--shard-count {n} has no effect with --shard {k_of_n} (which gives its own count); \
             use it with --shard env, or drop it"
        ),
        (None, Some(n)) => bail!(
            "--shard-count {n} has no effect without --shard env (the sweep is not split); \
             add --shard env, or drop it"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_count_counts_only_with_shard_env() {
        for (shard, count, ok) in [
            (None, None, true),
            (Some("env"), None, true),
            (Some("env"), Some(4), true),
            (Some("0/2"), None, true),
            (Some("0/2"), Some(2), false),
            (None, Some(2), false),
        ] {
            let r = shard_count_needs_env(shard, count);
            assert_eq!(r.is_ok(), ok, "{shard:?} {count:?}");
            if let Err(e) = r {
                assert!(e.to_string().contains("--shard env"), "{e}");
            }
        }
    }
}

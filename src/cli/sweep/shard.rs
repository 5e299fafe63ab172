//! `--shard K/N`: the K-th of N deterministic slices of a study's cases, K from 0 to N − 1.
//! Case `i` belongs to shard `i mod N` (interleaved rather than in blocks, so that every shard gets
//! a share of each part of a grid, whose neighbouring cases cost alike).
//!
//! Without `--shard` the slice comes from the scheduler when its variables are set:
//! Slurm job arrays (`SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN` of `SLURM_ARRAY_TASK_COUNT`,
//! so `--array=1-10` works as well as `0-9`), or a Kubernetes Indexed Job
//! (`JOB_COMPLETION_INDEX` of `--shards N`, the Job's `completions`, which Kubernetes does not
//! pass to the pod).

/// One slice of the cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(super) struct Shard {
    /// Which slice, `0..count`.
    pub(super) index: usize,
    /// How many slices.
    pub(super) count: usize,
}

impl Shard {
    /// Whether case `i` is in this slice.
    pub(super) fn has(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// `K/N`.
pub(super) fn parse(text: &str) -> Result<Shard, String> {
    let bad = || format!("--shard {text}: expected K/N, shard K of N with 0 ≤ K < N (e.g. 0/4)");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if n == 0 {
        return Err(format!("--shard {text}: N must be at least 1"));
    }
    if k >= n {
        return Err(format!("--shard {text}: K counts from 0, so it must be below N = {n}"));
    }
    Ok(Shard { index: k, count: n })
}

/// The slice to run: `--shard`, else the scheduler's variables read through `var`, else none.
pub(super) fn choose(
    flag: Option<&str>,
    shards: Option<usize>,
    var: impl Fn(&str) -> Option<String>,
) -> Result<Option<Shard>, String> {
    if let Some(text) = flag {
        return parse(text).map(Some);
    }
    let int = |name: &str| -> Result<Option<usize>, String> {
        var(name)
            .map(|v| v.trim().parse::<usize>().map_err(|_| format!("{name}={v} is not a whole number")))
            .transpose()
    };
    if let (Some(id), Some(count)) = (int("SLURM_ARRAY_TASK_ID")?, int("SLURM_ARRAY_TASK_COUNT")?) {
        let min = int("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let index = id
            .checked_sub(min)
            .ok_or_else(|| format!("SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}"))?;
        return parse(&format!("{index}/{count}"))
            .map(Some)
            .map_err(|e| format!("from Slurm's SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN: {e}"));
    }
    if let Some(index) = int("JOB_COMPLETION_INDEX")? {
        let count = shards.ok_or(
            "JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job): give the Job's completions as --shards N",
        )?;
        return parse(&format!("{index}/{count}"))
            .map(Some)
            .map_err(|e| format!("from Kubernetes' JOB_COMPLETION_INDEX and --shards: {e}"));
    }
    match shards {
        Some(_) => {
            Err("--shards N goes with a Kubernetes Indexed Job's JOB_COMPLETION_INDEX, which is not set; \
                        use --shard K/N"
                .into())
        }
        None => Ok(None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_come_from_the_flag_or_the_scheduler() {
        let none = |_: &str| None;
        assert_eq!(choose(Some("1/3"), None, none), Ok(Some(Shard { index: 1, count: 3 })));
        assert!(choose(Some("3/3"), None, none).unwrap_err().contains("below N"));
        assert!(choose(Some("0/0"), None, none).is_err());
        let slurm = |k: &str| match k {
            "SLURM_ARRAY_TASK_ID" => Some("5".into()),
            "SLURM_ARRAY_TASK_MIN" => Some("1".into()),
            "SLURM_ARRAY_TASK_COUNT" => Some("10".into()),
            _ => None,
        };
        assert_eq!(choose(None, None, slurm), Ok(Some(Shard { index: 4, count: 10 })));
        let k8s = |k: &str| (k == "JOB_COMPLETION_INDEX").then(|| "2".to_string());
        assert_eq!(choose(None, Some(4), k8s), Ok(Some(Shard { index: 2, count: 4 })));
        assert!(choose(None, None, k8s).unwrap_err().contains("--shards"));
        assert_eq!(choose(None, None, none), Ok(None));
    }
}

//! Which samples a process renders: `--shard K/N` (the samples whose
//! `id % N == K`), or the index a cluster gives: a Kubernetes Indexed Job
//! (`JOB_COMPLETION_INDEX` of `RAINFORGE_SHARDS`) or a Slurm array
//! (`SLURM_ARRAY_TASK_ID` of `SLURM_ARRAY_TASK_COUNT`, counted from
//! `SLURM_ARRAY_TASK_MIN`).

/// `K/N` with 0 <= K < N.
pub fn parse(s: &str) -> Result<(u64, u64), String> {
    let bad = || "expected K/N with 0 <= K < N".to_string();
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (u64, u64) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || k >= n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The shard the environment (`var`) gives, and where it came from; a
/// variable that is set but wrong is an error naming it.
pub fn of_env(
    var: impl Fn(&str) -> Option<String>,
) -> Result<Option<((u64, u64), &'static str)>, String> {
    let num = |name: &str| -> Result<Option<u64>, String> {
        match var(name) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse()
                .map(Some)
                .map_err(|_| format!("{name}={v:?} is not a whole number")),
        }
    };
    if let Some(k) = num("JOB_COMPLETION_INDEX")? {
        let n = num("RAINFORGE_SHARDS")?.ok_or_else(|| {
            "JOB_COMPLETION_INDEX is set but RAINFORGE_SHARDS (the job's completions) is not"
                .to_string()
        })?;
        return checked(k, n, "JOB_COMPLETION_INDEX of RAINFORGE_SHARDS").map(Some);
    }
    if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
        let n = num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
            "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not".to_string()
        })?;
        let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let k = id.checked_sub(min).ok_or_else(|| {
            format!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}")
        })?;
        return checked(k, n, "SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT").map(Some);
    }
    Ok(None)
}

fn checked(k: u64, n: u64, from: &'static str) -> Result<((u64, u64), &'static str), String> {
    if n == 0 || k >= n {
        return Err(format!(
            "{from}: shard {k} of {n} is not one of 0 to {}",
            n.saturating_sub(1)
        ));
    }
    Ok(((k, n), from))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shard_comes_from_the_flag_or_the_cluster() {
        assert_eq!(parse("2/3"), Ok((2, 3)));
        assert!(parse("3/3").is_err() && parse("1/0").is_err() && parse("x").is_err());
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let got = |pairs| of_env(env(pairs)).ok().flatten().map(|(s, _)| s);
        assert_eq!(got(&[]), None);
        assert_eq!(
            got(&[("JOB_COMPLETION_INDEX", "3"), ("RAINFORGE_SHARDS", "4")]),
            Some((3, 4))
        );
        assert_eq!(
            got(&[
                ("SLURM_ARRAY_TASK_ID", "5"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_MIN", "2")
            ]),
            Some((3, 4))
        );
        assert!(of_env(env(&[("JOB_COMPLETION_INDEX", "3")])).is_err());
        assert!(
            of_env(env(&[
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "4")
            ]))
            .is_err()
        );
    }
}

//! Running `gen-data` or `figure` on a Slurm cluster: the shard of a job-array task, read from
//! the array's environment, and the `sbatch` scripts of a sharded run (an array of shard jobs and
//! a merge job that waits for all of them).
//!
//! The scripts follow the usual Slurm habits: one array job (`#SBATCH --array=0-(K-1)`) whose
//! tasks read `SLURM_ARRAY_TASK_ID` through `gen-data --shard auto`, each writing its own shard
//! directory; a merge job submitted with `--dependency=afterok:<array id>`; logs in
//! `logs/%x-%A_%a.out` (array) and `logs/%x-%j.out` (merge). The merged data set is byte for byte
//! the one a single machine writes with the same flags.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail, ensure};

use crate::gen_data::Shard;

/// The shard of this Slurm job-array task: index `SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN`
/// (the minimum taken as 0 when unset), count `SLURM_ARRAY_TASK_COUNT`, else
/// `SLURM_ARRAY_TASK_MAX - SLURM_ARRAY_TASK_MIN + 1`. `var` looks up an environment variable.
/// Arrays with a step (`--array=0-9:2`) are refused: their tasks would not cover every shard.
pub fn shard_from_env(var: impl Fn(&str) -> Option<String>) -> Result<Shard> {
    let number = |name: &str| -> Result<Option<usize>> {
        match var(name) {
            None => Ok(None),
            Some(v) => match v.trim().parse() {
                Ok(n) => Ok(Some(n)),
                Err(_) => bail!("{name}={v:?} is not a whole number"),
            },
        }
    };
    let Some(id) = number("SLURM_ARRAY_TASK_ID")? else {
        bail!("--shard auto needs a Slurm job array (SLURM_ARRAY_TASK_ID is not set)");
    };
    let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
    let max = number("SLURM_ARRAY_TASK_MAX")?;
    if let Some(step) = number("SLURM_ARRAY_TASK_STEP")? {
        ensure!(
            step == 1,
            "--shard auto needs an array without a step (SLURM_ARRAY_TASK_STEP={step})"
        );
    }
    let count = match (number("SLURM_ARRAY_TASK_COUNT")?, max) {
        (Some(count), _) => count,
        (None, Some(max)) if max >= min => max - min + 1,
        _ => bail!(
            "--shard auto cannot tell the number of shards (set SLURM_ARRAY_TASK_COUNT or SLURM_ARRAY_TASK_MAX)"
        ),
    };
    ensure!(
        id >= min,
        "SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}"
    );
    Shard::parse(&format!("{}/{count}", id - min))
}

/// Which command a Slurm run shards.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Job {
    /// `gen-data --shard auto`, joined by `merge`.
    GenData,
    /// `figure --shard auto`, joined by `merge-figure`.
    Figure,
}

impl Job {
    /// The command each array task runs.
    pub fn command(self) -> &'static str {
        match self {
            Job::GenData => "gen-data",
            Job::Figure => "figure",
        }
    }

    /// The command the merge job runs.
    pub fn merge_command(self) -> &'static str {
        match self {
            Job::GenData => "merge",
            Job::Figure => "merge-figure",
        }
    }

    /// The array's script, in the script directory.
    pub fn array_script(self) -> String {
        format!("{}-array.sbatch", self.command())
    }

    /// The merge job's script, in the script directory.
    pub fn merge_script(self) -> String {
        format!("{}-merge.sbatch", self.command())
    }
}

/// A sharded run to submit to Slurm. Paths should be absolute: the jobs run on other machines
/// that share the file system.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmGenData {
    /// What it runs.
    pub job: Job,
    /// Number of shards K (array tasks).
    pub shards: usize,
    /// CPUs per shard job (`--cpus-per-task`; each shard runs that many threads).
    pub cpus: usize,
    /// Wall-time limit of each job (`--time`, Slurm's format, e.g. `02:00:00`), if any.
    pub time: Option<String>,
    /// Partition (`--partition`), if any.
    pub partition: Option<String>,
    /// The `adl` executable the jobs run.
    pub adl: PathBuf,
    /// Working directory of the jobs.
    pub workdir: PathBuf,
    /// Where the scripts, `logs/` and `shards/` go.
    pub script_dir: PathBuf,
    /// The merged output directory (the data set of gen-data, the figure's files).
    pub out: PathBuf,
    /// The flags every shard gets (parameters, seed, scenes), without `--out`, `--shard` and
    /// `--threads`.
    pub gen_data_flags: Vec<String>,
}

/// The scripts of a [`SlurmGenData`] run.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmScripts {
    /// `<command>-array.sbatch`: the array of shard jobs.
    pub array: String,
    /// `<command>-merge.sbatch`: the merge job.
    pub merge: String,
    /// `submit.sh`: submits both, the merge after the whole array succeeded, and prints the ids.
    pub submit: String,
}

/// The submit script in the script directory.
pub const SUBMIT_SCRIPT: &str = "submit.sh";

/// Quote a word for a POSIX shell.
pub fn shell_quote(word: &str) -> String {
    if !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,@+%".contains(c))
    {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

fn path_word(p: &Path) -> String {
    shell_quote(&p.display().to_string())
}

/// The shard directory of array task `i`.
pub fn shard_dir(script_dir: &Path, i: usize) -> PathBuf {
    script_dir.join("shards").join(format!("shard-{i}"))
}

/// Write the scripts' text (no file IO).
pub fn scripts(job: &SlurmGenData) -> Result<SlurmScripts> {
    ensure!(job.shards >= 1, "--shards must be at least 1");
    ensure!(job.cpus >= 1, "--cpus must be at least 1");
    for (name, v) in [("--time", &job.time), ("--partition", &job.partition)] {
        if let Some(v) = v {
            ensure!(
                !v.is_empty() && !v.chars().any(|c| c.is_whitespace() || c == '\''),
                "{name} {v:?} must be one word"
            );
        }
    }
    let logs = job.script_dir.join("logs");
    let header = |name: &str, log: &str, cpus: usize| {
        let mut h = format!(
            "#!/bin/bash\n#SBATCH --job-name={name}\n#SBATCH --cpus-per-task={cpus}\n#SBATCH --output={}\n",
            path_word(&logs.join(log))
        );
        if let Some(t) = &job.time {
            h.push_str(&format!("#SBATCH --time={t}\n"));
        }
        if let Some(p) = &job.partition {
            h.push_str(&format!("#SBATCH --partition={p}\n"));
        }
        h
    };
    let flags: Vec<String> = job.gen_data_flags.iter().map(|f| shell_quote(f)).collect();
    let (command, merge_command) = (job.job.command(), job.job.merge_command());
    let mut array = header(&format!("adl-{command}"), "%x-%A_%a.out", job.cpus);
    array.push_str(&format!(
        "#SBATCH --array=0-{last}\n\
         # Shard I of {k} of `{command}`: `--shard auto` reads SLURM_ARRAY_TASK_ID.\n\
         set -euo pipefail\n\
         cd {workdir}\n\
         exec {adl} {command} {flags} --shard auto --threads \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" \\\n    --out {shards}/shard-\"$SLURM_ARRAY_TASK_ID\"\n",
        last = job.shards - 1,
        k = job.shards,
        workdir = path_word(&job.workdir),
        adl = path_word(&job.adl),
        flags = flags.join(" "),
        cpus = job.cpus,
        shards = path_word(&job.script_dir.join("shards")),
    ));
    let shard_dirs: Vec<String> = (0..job.shards)
        .map(|i| path_word(&shard_dir(&job.script_dir, i)))
        .collect();
    let mut merge = header(&format!("adl-{command}-merge"), "%x-%j.out", 1);
    merge.push_str(&format!(
        "# Joins the {k} shards once the whole array has succeeded (submit.sh: afterok).\n\
         set -euo pipefail\n\
         cd {workdir}\n\
         exec {adl} {merge_command} --out {out} \\\n    {dirs}\n",
        k = job.shards,
        workdir = path_word(&job.workdir),
        adl = path_word(&job.adl),
        out = path_word(&job.out),
        dirs = shard_dirs.join(" \\\n    "),
    ));
    let submit = format!(
        "#!/bin/bash\n\
         # Submit the shard array, then the merge job that runs only if every shard succeeded.\n\
         set -euo pipefail\n\
         cd {dir}\n\
         array=$(sbatch --parsable {array_script})\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterok:\"$array\" {merge_script})\n\
         merge=${{merge%%;*}}\n\
         echo \"array job $array ({k} shards), merge job $merge\"\n",
        dir = path_word(&job.script_dir),
        k = job.shards,
        array_script = job.job.array_script(),
        merge_script = job.job.merge_script(),
    );
    Ok(SlurmScripts {
        array,
        merge,
        submit,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| map.get(k).cloned()
    }

    #[test]
    fn shard_comes_from_the_array_environment() {
        let s = shard_from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]))
        .unwrap();
        assert_eq!((s.index, s.count), (2, 4));
        // An array 3-6 without COUNT: index from MIN, count from MAX.
        let s = shard_from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "3"),
            ("SLURM_ARRAY_TASK_MAX", "6"),
        ]))
        .unwrap();
        assert_eq!((s.index, s.count), (2, 4));
        let outside = shard_from_env(env(&[])).unwrap_err().to_string();
        assert!(
            outside.contains("SLURM_ARRAY_TASK_ID is not set"),
            "{outside}"
        );
        for bad in [
            vec![
                ("SLURM_ARRAY_TASK_ID", "x"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ],
            vec![
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ],
            vec![("SLURM_ARRAY_TASK_ID", "1")],
            vec![
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_STEP", "2"),
            ],
        ] {
            let e = shard_from_env(env(&bad)).unwrap_err().to_string();
            assert_eq!(e.lines().count(), 1, "{bad:?}: {e}");
        }
    }

    #[test]
    fn scripts_name_every_shard_and_chain_the_merge() {
        let job = SlurmGenData {
            job: Job::GenData,
            shards: 3,
            cpus: 2,
            time: Some("01:00:00".into()),
            partition: None,
            adl: "/opt/adl bin/adl".into(),
            workdir: "/work".into(),
            script_dir: "/work/out/slurm".into(),
            out: "/work/out/gen-data".into(),
            gen_data_flags: vec![
                "--m".into(),
                "4".into(),
                "--scenes".into(),
                "/work/scenes".into(),
            ],
        };
        let s = scripts(&job).unwrap();
        assert!(s.array.contains("#SBATCH --array=0-2\n"), "{}", s.array);
        assert!(s.array.contains("#SBATCH --cpus-per-task=2\n"));
        assert!(s.array.contains("#SBATCH --time=01:00:00\n"));
        assert!(!s.array.contains("--partition"));
        assert!(s.array.contains("logs/%x-%A_%a.out"));
        assert!(
            s.array.contains(
                "exec '/opt/adl bin/adl' gen-data --m 4 --scenes /work/scenes --shard auto"
            )
        );
        for i in 0..3 {
            assert!(
                s.merge
                    .contains(&format!("/work/out/slurm/shards/shard-{i}"))
            );
        }
        assert!(!s.merge.contains("shard-3"));
        assert!(s.merge.contains("merge --out /work/out/gen-data"));
        assert!(
            s.submit
                .contains("--dependency=afterok:\"$array\" gen-data-merge.sbatch")
        );
        let mut bad = job.clone();
        bad.time = Some("1 hour".into());
        assert!(scripts(&bad).is_err());
        bad.time = None;
        bad.shards = 0;
        assert!(scripts(&bad).is_err());
        let figure = scripts(&SlurmGenData {
            job: Job::Figure,
            ..job
        })
        .unwrap();
        assert!(
            figure
                .array
                .contains("exec '/opt/adl bin/adl' figure --m 4")
        );
        assert!(
            figure
                .merge
                .contains("merge-figure --out /work/out/gen-data")
        );
        assert!(
            figure
                .submit
                .contains("afterok:\"$array\" figure-merge.sbatch")
        );
    }

    #[test]
    fn shell_quote_leaves_plain_words_and_quotes_the_rest() {
        assert_eq!(shell_quote("/a/b-c_1.toml"), "/a/b-c_1.toml");
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
        assert_eq!(shell_quote(""), "''");
    }
}

//! `claymd sweep FILE --slurm`: the sweep as Slurm job arrays.
//!
//! One array task is one job of the sweep (`claymd sweep FILE --task ID`): tasks 0…P−1 are
//! the shared preparations, tasks P…P+R−1 the runs. The preparations are one array, the runs
//! a second one that starts only once every preparation has finished well
//! (`--dependency=afterok`), and a last job writes `summary.csv` and the overlay plots once
//! every run task has ended (`--dependency=afterany`). Only the tasks whose run is not
//! complete are submitted, so submitting again continues an interrupted sweep: a task killed
//! at its time limit checkpointed on Slurm's SIGTERM and resumes bitwise.
//!
//! Three files are written to `OUTPUT/slurm/`: `sweep.sbatch` (one array task),
//! `summarize.sbatch` and `submit.sh` (the `sbatch` calls, which `--slurm` runs unless
//! `--dry-run`).

use crate::sweep::{Expanded, SweepError};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The `sbatch` options of the array tasks.
pub(crate) struct Options {
    pub(crate) partition: Option<String>,
    pub(crate) time: Option<String>,
    pub(crate) cpus_per_task: usize,
    pub(crate) max_parallel: Option<usize>,
    pub(crate) account: Option<String>,
}

impl Options {
    /// Every problem of the options at once, naming the flag and what it accepts.
    pub(crate) fn check(&self) -> Result<(), String> {
        let mut problems = Vec::new();
        for (flag, v) in [("--partition", &self.partition), ("--account", &self.account)] {
            if let Some(v) = v {
                if v.is_empty() || !v.chars().all(|c| c.is_ascii_alphanumeric() || "_.-".contains(c)) {
                    problems.push(format!("{flag} {v:?}: a Slurm name (letters, digits, '_', '.', '-')"));
                }
            }
        }
        if let Some(t) = &self.time {
            if !valid_time(t) {
                problems.push(format!("--time {t:?}: one of MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS"));
            }
        }
        if self.cpus_per_task == 0 {
            problems.push("--cpus-per-task 0: at least 1".into());
        }
        if self.max_parallel == Some(0) {
            problems.push("--max-parallel 0: at least 1".into());
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(problems.join("\n  "))
        }
    }
}

/// A Slurm time limit: `MM`, `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM` or `D-HH:MM:SS`.
fn valid_time(t: &str) -> bool {
    let digits = |s: &str| !s.is_empty() && s.len() <= 4 && s.chars().all(|c| c.is_ascii_digit());
    let (days, clock) = match t.split_once('-') {
        Some((d, c)) => (Some(d), c),
        None => (None, t),
    };
    let parts: Vec<&str> = clock.split(':').collect();
    if !parts.iter().all(|p| digits(p)) || days.is_some_and(|d| !digits(d)) {
        return false;
    }
    (1..=3).contains(&parts.len())
}

/// `s` as one shell word.
fn quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "/._-=+:,@%".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

fn quote_path(p: &Path) -> String {
    quote(&p.display().to_string())
}

/// Sorted task ids as a Slurm array list: `0-3,5,7-8`.
fn ranges(ids: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut k = 0;
    while k < ids.len() {
        let mut e = k;
        while e + 1 < ids.len() && ids[e + 1] == ids[e] + 1 {
            e += 1;
        }
        parts.push(if e == k { ids[k].to_string() } else { format!("{}-{}", ids[k], ids[e]) });
        k = e + 1;
    }
    parts.join(",")
}

/// The job name of every job of the sweep: `claymd-<output folder name>` (how a new
/// submission finds jobs of the sweep that are still queued or running).
fn job_name(out: &Path) -> String {
    let leaf = out.file_name().map_or_else(|| "sweep".to_string(), |s| s.to_string_lossy().into_owned());
    let clean: String = leaf.chars().map(|c| if c.is_ascii_alphanumeric() || "_.-".contains(c) { c } else { '_' }).collect();
    format!("claymd-{clean}")
}

/// The `#SBATCH` lines both scripts share, each with a comment line saying what it does.
fn common_directives(w: &mut String, name: &str, opts: &Options) {
    w.push_str(&format!("# the name squeue shows (and the first part of the log names)\n#SBATCH --job-name={name}\n"));
    if let Some(p) = &opts.partition {
        w.push_str(&format!("# the partition (queue) to run in\n#SBATCH --partition={p}\n"));
    }
    if let Some(a) = &opts.account {
        w.push_str(&format!("# the account charged for the node-hours\n#SBATCH --account={a}\n"));
    }
}

/// The three files, as (file name, text); `todo` are the ids of the tasks not complete.
fn scripts(ex: &Expanded, set: &[String], opts: &Options, cwd: &Path, exe: &Path, todo: &[usize]) -> [(String, String); 3] {
    let name = job_name(&ex.out);
    let logs = ex.out.join("slurm").join("logs");
    let mut task = String::new();
    task.push_str("#!/usr/bin/env bash\n");
    task.push_str(&format!("# One array task of the claymd sweep {}: one run (or shared preparation),\n", ex.file.display()));
    task.push_str("# written by `claymd sweep --slurm`. Task ids 0..P-1 are the shared preparations, the\n");
    task.push_str("# next ones the runs; `claymd sweep FILE --dry-run` lists them in this order.\n");
    task.push_str("# The array ranges and dependencies are given by submit.sh, next to this file.\n");
    common_directives(&mut task, &name, opts);
    task.push_str(&format!(
        "# one log per task: %A is the array's job id, %a the task id\n#SBATCH --output={}/%x-%A_%a.out\n",
        logs.display()
    ));
    task.push_str("# one process per task, with its threads on the cores of one node\n#SBATCH --nodes=1\n#SBATCH --ntasks=1\n");
    task.push_str(&format!("# threads of one run (claymd reads SLURM_CPUS_PER_TASK)\n#SBATCH --cpus-per-task={}\n", opts.cpus_per_task));
    if let Some(t) = &opts.time {
        task.push_str(&format!(
            "# the time limit of one task: at the limit Slurm sends SIGTERM, claymd writes a\n# checkpoint and stops, and submitting again continues the run bitwise\n#SBATCH --time={t}\n"
        ));
    }
    task.push_str(&format!(
        "# run in the folder the sweep was submitted from (the sweep's paths are relative to it)\n#SBATCH --chdir={}\n",
        cwd.display()
    ));
    task.push_str("\nset -euo pipefail\n");
    task.push_str("# the claymd that wrote this script (set CLAYMD to use another build)\n");
    task.push_str(&format!("CLAYMD=${{CLAYMD:-{}}}\n", quote_path(exe)));
    task.push_str("# srun makes a job step, so that `scancel --signal=TERM` reaches claymd (which then\n");
    task.push_str("# checkpoints); it is given the cores of the task explicitly (srun does not inherit them)\n");
    let mut cmd = format!(
        "exec srun --ntasks=1 --cpus-per-task=\"$SLURM_CPUS_PER_TASK\" \"$CLAYMD\" sweep {} --task \"$SLURM_ARRAY_TASK_ID\"",
        quote_path(&ex.file)
    );
    for s in set {
        cmd.push_str(&format!(" --set {}", quote(s)));
    }
    task.push_str(&cmd);
    task.push('\n');

    let mut summ = String::new();
    summ.push_str("#!/usr/bin/env bash\n");
    summ.push_str(&format!("# summary.csv and overlay plots of the claymd sweep {}, once its runs have ended\n", ex.file.display()));
    summ.push_str(
        "# (written by `claymd sweep --slurm`; submitted by submit.sh). It lists the runs still\n# missing and fails if there are any.\n",
    );
    common_directives(&mut summ, &name, opts);
    summ.push_str(&format!("# its log: %j is its job id\n#SBATCH --output={}/%x-summary-%j.out\n", logs.display()));
    summ.push_str("# one core for a few minutes is plenty\n#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n#SBATCH --time=00:15:00\n");
    summ.push_str(&format!("# run in the folder the sweep was submitted from\n#SBATCH --chdir={}\n", cwd.display()));
    summ.push_str("\nset -euo pipefail\n");
    summ.push_str(&format!("CLAYMD=${{CLAYMD:-{}}}\n", quote_path(exe)));
    let mut cmd = format!("exec \"$CLAYMD\" sweep {} --summarize", quote_path(&ex.file));
    for s in set {
        cmd.push_str(&format!(" --set {}", quote(s)));
    }
    summ.push_str(&cmd);
    summ.push('\n');

    let p = ex.preps.len();
    let (todo_preps, todo_runs): (Vec<usize>, Vec<usize>) = todo.iter().partition(|&&k| k < p);
    let throttle = opts.max_parallel.map_or_else(String::new, |k| format!("%{k}"));
    let mut sub = String::new();
    sub.push_str("#!/usr/bin/env bash\n");
    sub.push_str(&format!("# Submit the claymd sweep {} to Slurm (written by `claymd sweep --slurm`).\n", ex.file.display()));
    sub.push_str("# It holds the tasks that were not complete when it was written; to continue a sweep later,\n");
    sub.push_str("# run `claymd sweep FILE --slurm` again, which rewrites this file with what is left.\n");
    sub.push_str("set -euo pipefail\ncd \"$(dirname \"$0\")\"\n");
    sub.push_str(&format!("mkdir -p {}\n", quote_path(&logs)));
    sub.push_str("# sbatch --parsable prints JOBID or JOBID;CLUSTER: keep the id\njobid() { local id; id=$(sbatch --parsable \"$@\"); echo \"${id%%;*}\"; }\n");
    let mut after = String::new();
    if !todo_preps.is_empty() {
        sub.push_str(&format!(
            "# 1. the shared preparations: array tasks {}{}\nprep=$(jobid --array={}{throttle} sweep.sbatch)\necho \"preparations: job $prep\"\n",
            ranges(&todo_preps),
            if throttle.is_empty() { String::new() } else { format!(", at most {} at a time", &throttle[1..]) },
            ranges(&todo_preps)
        ));
        after = " --dependency=afterok:$prep --kill-on-invalid-dep=yes".into();
    }
    if !todo_runs.is_empty() {
        sub.push_str(&format!(
            "# 2. the runs: array tasks {}{}{}\nruns=$(jobid --array={}{throttle}{after} sweep.sbatch)\necho \"runs: job $runs\"\n",
            ranges(&todo_runs),
            if throttle.is_empty() { String::new() } else { format!(", at most {} at a time", &throttle[1..]) },
            if after.is_empty() { "" } else { ",\n#    started once every preparation has finished well (and cancelled if one fails)" },
            ranges(&todo_runs)
        ));
        sub.push_str("# 3. summary.csv and the overlay plots, once every run task has ended, well or not\n");
        sub.push_str("summary=$(jobid --dependency=afterany:$runs summarize.sbatch)\necho \"summary: job $summary\"\n");
    } else {
        sub.push_str("# 2. every run is complete: only the summary\nsummary=$(jobid");
        sub.push_str(if after.is_empty() { "" } else { " --dependency=afterok:$prep" });
        sub.push_str(" summarize.sbatch)\necho \"summary: job $summary\"\n");
    }
    [("sweep.sbatch".into(), task), ("summarize.sbatch".into(), summ), ("submit.sh".into(), sub)]
}

/// The claymd binary now running (a rebuilt one shows as "PATH (deleted)" on Linux).
fn current_exe() -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the claymd binary: {e}"))?;
    Ok(match exe.to_str().and_then(|s| s.strip_suffix(" (deleted)")) {
        Some(s) => PathBuf::from(s),
        None => exe,
    })
}

/// Jobs of this sweep still queued or running (their ids), where squeue can say.
fn active_jobs(name: &str) -> Option<Vec<String>> {
    let o = std::process::Command::new("squeue").args(["--noheader", "--name", name, "--format=%i"]).output().ok()?;
    if !o.status.success() {
        return None;
    }
    Some(String::from_utf8_lossy(&o.stdout).split_whitespace().map(str::to_string).collect())
}

/// Write the scripts and, unless `dry_run`, submit them.
pub(crate) fn submit(ex: &Expanded, set: &[String], opts: &Options, dry_run: bool) -> Result<ExitCode, SweepError> {
    let cwd = std::env::current_dir().map_err(|e| format!("the working folder: {e}"))?;
    let exe = current_exe()?;
    let dir = ex.out.join("slurm");
    std::fs::create_dir_all(dir.join("logs")).map_err(|e| claymd::Error::io(&dir, e))?;
    let todo_ids: Vec<usize> = ex.tasks().enumerate().filter(|(_, j)| ex.pending(j)).map(|(k, _)| k).collect();
    let todo = todo_ids.len();
    let name = job_name(&ex.out);
    if !dry_run && todo > 0 {
        if let Some(active) = active_jobs(&name) {
            if !active.is_empty() {
                return Err(format!(
                    "jobs of this sweep ({name}) are still queued or running: {}; wait for them to end or `scancel --name={name}` first",
                    active.join(" ")
                )
                .into());
            }
        }
    }
    let files = scripts(ex, set, opts, &cwd, &exe, &todo_ids);
    for (f, text) in &files {
        let path = dir.join(f);
        claymd::io::write_atomic(&path, text.as_bytes())?;
        eprintln!("wrote {}", path.display());
    }
    let submit = dir.join("submit.sh");
    eprintln!("{todo} of {} task(s) to run", ex.preps.len() + ex.jobs.len());
    if dry_run {
        eprintln!("dry run: submit with `bash {}`", submit.display());
        return Ok(ExitCode::SUCCESS);
    }
    let o = std::process::Command::new("bash").arg(&submit).output().map_err(|e| format!("cannot run bash {}: {e}", submit.display()))?;
    print!("{}", String::from_utf8_lossy(&o.stdout));
    eprint!("{}", String::from_utf8_lossy(&o.stderr));
    if !o.status.success() {
        return Err(format!("submitting with {} failed ({}); is sbatch on PATH?", submit.display(), o.status).into());
    }
    eprintln!(
        "follow with `squeue --name={name}`; task logs in {}; summary: {}",
        dir.join("logs").display(),
        ex.out.join("summary.csv").display()
    );
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_lists_are_compressed_into_ranges() {
        assert_eq!(ranges(&[0, 1, 2, 3, 5, 7, 8]), "0-3,5,7-8");
        assert_eq!(ranges(&[4]), "4");
        assert_eq!(ranges(&[]), "");
    }

    #[test]
    fn time_limits_in_slurm_forms_are_accepted_and_others_refused() {
        for t in ["30", "30:00", "12:00:00", "2-00", "2-12:00", "1-00:00:00"] {
            assert!(valid_time(t), "{t}");
        }
        for t in ["", "1h", "12:00:00:00", "-1", "1-", "1:2:3:4", "a-01"] {
            assert!(!valid_time(t), "{t}");
        }
    }

    #[test]
    fn words_are_quoted_for_the_shell() {
        assert_eq!(quote("friction.mu=0.5"), "friction.mu=0.5");
        assert_eq!(quote("interaction.preset=\"kaolinite-ph8\""), "'interaction.preset=\"kaolinite-ph8\"'");
        assert_eq!(quote("it's"), r"'it'\''s'");
    }
}

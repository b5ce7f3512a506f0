//! The README's Slurm recipe ("Larger than one machine") on a real single-node Slurm: its job
//! array of shards and its merge job, submitted with `--dependency=afterok`, run as the README
//! has them (with `speedbump` being this build's binary), and the merged `summary.csv` equals a
//! single run's, row by row.
//!
//! `tests/slurm/start.sh` starts (or reuses) a private munged, slurmctld and slurmd; the test
//! stops the daemons it started when it ends, passed or failed, once no other run uses them, and
//! leaves running those it found running. Where they cannot start the test is skipped, saying
//! why, except under `CI=true`, where it fails instead.

mod common;
use common::*;

use std::fs::File;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// How long the array and the merge may take together; they need a few seconds.
const TIMEOUT: Duration = Duration::from_secs(300);

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The folder `tests/slurm/start.sh` keeps the cluster in.
fn slurm_dir() -> PathBuf {
    std::env::var_os("SPEEDBUMP_SLURM_DIR")
        .map_or_else(|| PathBuf::from("/tmp/speedbump-slurm"), PathBuf::from)
}

/// The configuration `tests/slurm/start.sh` writes, in its folder.
fn slurm_conf() -> PathBuf {
    slurm_dir().join("slurm.conf")
}

/// A Slurm client command (sbatch, scontrol, ...) that talks to the test cluster.
fn slurm(program: &str) -> Command {
    let mut c = Command::new(program);
    c.env("SLURM_CONF", slurm_conf()).stdin(Stdio::null());
    c
}

/// `flock(2)` with operation `op` on `file`.
fn flock(file: &File, op: libc::c_int) -> std::io::Result<()> {
    // SAFETY: flock reads nothing but the descriptor, which `file` keeps open for the call.
    match unsafe { libc::flock(file.as_raw_fd(), op) } {
        0 => Ok(()),
        _ => Err(std::io::Error::last_os_error()),
    }
}

/// The daemons `tests/slurm/start.sh` started for this test (its `started NAME` lines). Dropping
/// it stops them, and only them, with `tests/slurm/stop.sh`, so they end with the test even when
/// it panics; daemons the script found running were not started here and keep running.
///
/// Every run holds `users.lock` in the cluster's folder shared from before its start until it
/// ends, and stops its daemons under the lock held exclusively: a run that reuses a cluster
/// another run started is not left without it, and a start waits for a stop to finish.
struct Cluster {
    started: Vec<String>,
    users: File,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if self.started.is_empty() {
            return;
        }
        let _ = flock(&self.users, libc::LOCK_UN);
        if flock(&self.users, libc::LOCK_EX | libc::LOCK_NB).is_err() {
            eprintln!("another run uses the Slurm daemons this test started: waiting for it");
            // Stopped whatever the lock says: they were started here.
            let _ = flock(&self.users, libc::LOCK_EX);
        }
        let stop = Command::new("bash")
            .arg(manifest().join("tests/slurm/stop.sh"))
            .args(&self.started)
            .stdin(Stdio::null())
            .output();
        match stop {
            Ok(out) if out.status.success() => {}
            Ok(out) => eprintln!(
                "tests/slurm/stop.sh {} exited with {}:\n{}",
                self.started.join(" "),
                out.status,
                String::from_utf8_lossy(&out.stderr)
            ),
            Err(e) => eprintln!("cannot run bash tests/slurm/stop.sh: {e}"),
        }
    }
}

/// Starts the cluster, or finds it running (the script returns at once then); `Err` says why
/// it cannot run here, having stopped again whatever the failed start had started.
fn start_cluster() -> Result<Cluster, String> {
    let dir = slurm_dir();
    let users = std::fs::create_dir_all(&dir)
        .and_then(|()| File::create(dir.join("users.lock")))
        .and_then(|users| flock(&users, libc::LOCK_SH).map(|()| users))
        .map_err(|e| format!("cannot lock {}/users.lock: {e}", dir.display()))?;
    let out = Command::new("bash")
        .arg(manifest().join("tests/slurm/start.sh"))
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("cannot run bash tests/slurm/start.sh: {e}"))?;
    let cluster = Cluster {
        started: String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| l.strip_prefix("started "))
            .map(|name| name.trim().to_owned())
            .collect(),
        users,
    };
    if !out.status.success() {
        return Err(format!(
            "tests/slurm/start.sh exited with {}:\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let sinfo = slurm("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .map_err(|e| format!("cannot run sinfo: {e}"))?;
    let state = String::from_utf8_lossy(&sinfo.stdout).trim().to_string();
    if !sinfo.status.success() || state != "idle" && state != "mixed" {
        return Err(format!("sinfo shows the node as `{state}`, not idle"));
    }
    Ok(cluster)
}

/// The first fenced code block after `after` in `text` that contains `marker`.
fn code_block<'a>(text: &'a str, after: &str, marker: &str) -> &'a str {
    let start = text
        .find(after)
        .unwrap_or_else(|| panic!("README: no `{after}`"));
    let mut rest = &text[start..];
    while let Some(open) = rest.find("```sh\n") {
        let body = &rest[open + 6..];
        let close = body.find("\n```").expect("README: unclosed code block");
        if body[..close].contains(marker) {
            return &body[..=close];
        }
        rest = &body[close + 4..];
    }
    panic!("README: no code block with `{marker}` after `{after}`");
}

/// `text` with each `speedbump <command>` replaced by this build's binary.
fn with_binary(text: &str, commands: &[&str]) -> String {
    let bin = env!("CARGO_BIN_EXE_speedbump");
    let mut out = text.to_string();
    for c in commands {
        let from = format!("speedbump {c}");
        assert_eq!(out.matches(&from).count(), 1, "README: `{from}` in\n{text}");
        out = out.replace(&from, &format!("'{bin}' {c}"));
    }
    out
}

/// One line per job (an array gives one per task): `scontrol show job -o`.
fn job_lines(id: &str) -> Vec<String> {
    let out = slurm("scontrol")
        .args(["show", "job", "-o", id])
        .output()
        .unwrap();
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| l.starts_with("JobId="))
        .map(str::to_owned)
        .collect()
}

/// The value of `key=` in an `scontrol show job -o` line.
fn field<'a>(line: &'a str, key: &str) -> &'a str {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(key)?.strip_prefix('='))
        .unwrap_or("")
}

/// Cancels the submitted jobs if the test ends before they do, so none is left pending; made
/// after the `Cluster`, it is dropped before it, while the controller still runs.
struct Jobs(Vec<String>);

impl Drop for Jobs {
    fn drop(&mut self) {
        if !self.0.is_empty() {
            let _ = slurm("scancel").args(&self.0).output();
        }
    }
}

/// What a failed wait shows: every job's state and exit code, and the jobs' output files.
fn report(dir: &Path, ids: &[String]) -> String {
    let mut s = String::new();
    for id in ids {
        for l in job_lines(id) {
            s += &format!(
                "job {} task {}: {} ({}), exit {}\n",
                field(&l, "JobId"),
                field(&l, "ArrayTaskId"),
                field(&l, "JobState"),
                field(&l, "Reason"),
                field(&l, "ExitCode")
            );
        }
    }
    let mut outs: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "out"))
        .collect();
    outs.sort();
    for p in outs {
        s += &format!(
            "--- {}\n{}",
            p.display(),
            std::fs::read_to_string(&p).unwrap_or_default()
        );
    }
    s
}

/// Waits until the merge job has run; panics, with the jobs' states, on a job that failed, a
/// dependency that can never be satisfied, or the timeout.
fn wait_for_merge(dir: &Path, array: &str, merge: &str) {
    let ids = [array.to_string(), merge.to_string()];
    let started = Instant::now();
    loop {
        let line = job_lines(merge).into_iter().next().unwrap_or_default();
        match field(&line, "JobState") {
            "COMPLETED" => return,
            "PENDING" if field(&line, "Reason") == "DependencyNeverSatisfied" => panic!(
                "the merge job waits on `afterok` forever: a shard did not exit 0\n{}",
                report(dir, &ids)
            ),
            "PENDING" | "RUNNING" | "CONFIGURING" | "COMPLETING" => {}
            state => panic!("the merge job ended {state}\n{}", report(dir, &ids)),
        }
        assert!(
            started.elapsed() < TIMEOUT,
            "the jobs did not finish within {TIMEOUT:?}\n{}",
            report(dir, &ids)
        );
        std::thread::sleep(Duration::from_millis(250));
    }
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .map(str::to_owned)
        .collect()
}

fn assert_ran(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what}: {}\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn readme_slurm_recipe_merges_what_a_single_run_writes() {
    let _cluster = match start_cluster() {
        Ok(cluster) => cluster,
        Err(why) => {
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "Slurm did not start, and with CI=true this test may not be skipped: {why}"
            );
            eprintln!("skipped: Slurm did not start: {why}");
            return;
        }
    };
    let readme = std::fs::read_to_string(manifest().join("README.md")).unwrap();
    let section = "### Larger than one machine";
    let array_sh = code_block(&readme, section, "#SBATCH --array");
    let submit = code_block(&readme, section, "sbatch --parsable");
    let shards: usize = array_sh
        .split("--shard \"$SLURM_ARRAY_TASK_ID/")
        .nth(1)
        .and_then(|s| s.split('"').next()?.parse().ok())
        .expect("README: array.sh has --shard \"$SLURM_ARRAY_TASK_ID/N\"");
    assert!(
        array_sh.contains(&format!("--array=0-{}\n", shards - 1)),
        "README: the array does not run shards 0..{shards}:\n{array_sh}"
    );
    assert!(submit.contains("--dependency=afterok:$jid"), "{submit}");

    let dir = workdir();
    let single = run_in(
        dir.path(),
        ["study", "studies/sweep.toml", "-q", "--out", "single"],
    );
    assert_ran(&single, "the single run");

    std::fs::write(
        dir.path().join("array.sh"),
        with_binary(array_sh, &["study"]),
    )
    .unwrap();
    // The README's submission as it stands, then the array's job id for the wait.
    let script = format!(
        "{}echo \"array job $jid\"\n",
        with_binary(submit, &["merge"])
    );
    let out = slurm("bash")
        .args(["-euc", &script])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_ran(&out, "the README's submission");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let after = |prefix: &str| -> String {
        stdout
            .lines()
            .find_map(|l| l.strip_prefix(prefix))
            .unwrap_or_else(|| panic!("no `{prefix}` in the submission's output:\n{stdout}"))
            .trim()
            .to_string()
    };
    let array = after("array job ");
    let merge = after("Submitted batch job ");
    let jobs = Jobs(vec![array.clone(), merge.clone()]);

    wait_for_merge(dir.path(), &array, &merge);
    let tasks = job_lines(&array);
    assert_eq!(tasks.len(), shards, "{}", report(dir.path(), &jobs.0));
    for t in &tasks {
        assert_eq!(
            (field(t, "JobState"), field(t, "ExitCode")),
            ("COMPLETED", "0:0"),
            "{t}"
        );
    }
    let merged_job = job_lines(&merge).remove(0);
    assert_eq!(field(&merged_job, "ExitCode"), "0:0", "{merged_job}");

    let results = dir.path().join("results/sweep");
    for k in 0..shards {
        let part = results.join(format!("parts/part-{k}-of-{shards}.parquet"));
        assert!(part.is_file(), "{}", part.display());
    }
    let whole = lines(&dir.path().join("single/summary.csv"));
    let merged = lines(&results.join("summary.csv"));
    // studies/sweep.toml: 3 bumps × 14 speeds × 5 payloads, and the header.
    assert_eq!(whole.len(), 211);
    assert_eq!(merged.len(), whole.len());
    for (i, (m, w)) in merged.iter().zip(&whole).enumerate() {
        assert_eq!(m, w, "summary.csv line {}", i + 1);
    }
    assert!(results.join("summary.parquet").is_file());
}

//! End-to-end test of `adl slurm gen-data` and `adl slurm figure` against a real single-node Slurm: the test writes a
//! `slurm.conf` for this machine into a temporary directory, starts its own `munged`,
//! `slurmctld` and `slurmd` (foreground children, stopped by pid when the test ends, also on
//! failure), submits a small sharded run through the generated scripts, waits for the merge job
//! and checks the merged data set (and the merged figure) against a one-machine run, byte for
//! byte.
//!
//! Needs Debian's `slurm-wlm` and `munge` (`cargo xtask test` installs them as root) and root
//! (the node daemon runs the jobs as the submitting user, here root, as on a single-user node).

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use adl_e2e::{adl_command, workspace};

/// Daemons this test started; dropped (also when a test assertion fails) they are killed by pid.
struct Daemons(Vec<(&'static str, Child)>);

impl Drop for Daemons {
    fn drop(&mut self) {
        for (name, child) in self.0.iter_mut().rev() {
            let _ = child.kill();
            let _ = child.wait();
            eprintln!("stopped {name} (pid {})", child.id());
        }
    }
}

/// A program from PATH or /usr/sbin (where Debian puts the daemons).
fn program(name: &str) -> PathBuf {
    let sbin = Path::new("/usr/sbin").join(name);
    if sbin.is_file() {
        return sbin;
    }
    std::env::var_os("PATH")
        .and_then(|paths| {
            std::env::split_paths(&paths)
                .map(|d| d.join(name))
                .find(|p| p.is_file())
        })
        .unwrap_or_else(|| {
            panic!(
                "{name} not found: install slurm-wlm and munge (`cargo xtask test` does so as root)"
            )
        })
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("no free port")
}

fn output(cmd: &mut Command) -> String {
    let o = cmd.output().expect("cannot run");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn wait_for(what: &str, limit: Duration, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(
            start.elapsed() < limit,
            "timed out after {limit:?} waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[test]
fn sharded_gen_data_and_figure_run_as_slurm_arrays_and_merge_to_the_one_machine_outputs() {
    let started = Instant::now();
    let uid = output(Command::new("id").arg("-u"));
    assert_eq!(
        uid.trim(),
        "0",
        "the Slurm test runs its own slurmd and needs root"
    );
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    // munged wants every directory above its socket searchable by all.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(t, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let mut random = std::fs::File::open("/dev/urandom").unwrap();
    let mut key = vec![0u8; 1024];
    std::io::Read::read_exact(&mut random, &mut key).unwrap();
    std::fs::write(t.join("munge.key"), &key).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(t.join("munge.key"), std::fs::Permissions::from_mode(0o400))
            .unwrap();
    }
    for d in ["state", "spool"] {
        std::fs::create_dir(t.join(d)).unwrap();
    }
    let host = output(Command::new("hostname").arg("-s"))
        .trim()
        .to_string();
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let p = |name: &str| t.join(name).display().to_string();
    let conf = format!(
        "ClusterName=adltest\n\
         SlurmctldHost={host}(127.0.0.1)\n\
         SlurmctldPort={ctld}\n\
         SlurmdPort={slurmd}\n\
         SlurmUser=root\n\
         SlurmdUser=root\n\
         AuthType=auth/munge\n\
         CredType=cred/munge\n\
         AuthInfo=socket={socket}\n\
         ProctrackType=proctrack/linuxproc\n\
         TaskPlugin=task/none\n\
         JobAcctGatherType=jobacct_gather/none\n\
         SelectType=select/cons_tres\n\
         SelectTypeParameters=CR_CPU\n\
         ReturnToService=2\n\
         MpiDefault=none\n\
         StateSaveLocation={state}\n\
         SlurmdSpoolDir={spool}\n\
         SlurmctldPidFile={ctld_pid}\n\
         SlurmdPidFile={slurmd_pid}\n\
         SlurmctldLogFile={ctld_log}\n\
         SlurmdLogFile={slurmd_log}\n\
         NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory=2000 State=UNKNOWN\n\
         PartitionName=adltest Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
        ctld = free_port(),
        slurmd = free_port(),
        socket = p("munge.socket"),
        state = p("state"),
        spool = p("spool"),
        ctld_pid = p("slurmctld.pid"),
        slurmd_pid = p("slurmd.pid"),
        ctld_log = p("slurmctld.log"),
        slurmd_log = p("slurmd.log"),
    );
    let conf_path = t.join("slurm.conf");
    std::fs::write(&conf_path, conf).unwrap();
    let log = |name: &str| std::fs::File::create(t.join(name)).unwrap();

    let mut daemons = Daemons(Vec::new());
    let munged = Command::new(program("munged"))
        .args(["--foreground", "--force"])
        .arg(format!("--key-file={}", p("munge.key")))
        .arg(format!("--socket={}", p("munge.socket")))
        .arg(format!("--pid-file={}", p("munged.pid")))
        .arg(format!("--seed-file={}", p("munged.seed")))
        .stdout(Stdio::null())
        .stderr(log("munged.out"))
        .spawn()
        .expect("cannot start munged");
    daemons.0.push(("munged", munged));
    wait_for("munged's socket", Duration::from_secs(20), || {
        t.join("munge.socket").exists()
    });
    for (name, file) in [("slurmctld", "slurmctld.out"), ("slurmd", "slurmd.out")] {
        let child = Command::new(program(name))
            .arg("-D")
            .arg("-f")
            .arg(&conf_path)
            .env("SLURM_CONF", &conf_path)
            .stdout(Stdio::null())
            .stderr(log(file))
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        daemons.0.push((name, child));
        if name == "slurmctld" {
            wait_for("slurmctld to answer", Duration::from_secs(30), || {
                Command::new(program("sinfo"))
                    .env("SLURM_CONF", &conf_path)
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .status()
                    .is_ok_and(|s| s.success())
            });
        }
    }
    let sinfo = || {
        output(
            Command::new(program("sinfo"))
                .args(["-h", "-o", "%T"])
                .env("SLURM_CONF", &conf_path),
        )
    };
    wait_for("the node to be idle", Duration::from_secs(60), || {
        sinfo().trim() == "idle"
    });
    let ready = started.elapsed();

    // The sharded run, submitted through the generated scripts.
    let flags = ["--m", "4", "--n", "5", "--trials", "2", "--seed", "7"];
    let (job_dir, merged) = (t.join("job"), t.join("merged"));
    let mut args = vec!["slurm", "gen-data", "--shards", "3", "--cpus", "1"];
    args.extend(flags);
    let (job_s, merged_s) = (job_dir.display().to_string(), merged.display().to_string());
    args.extend([
        "--script-dir",
        job_s.as_str(),
        "--out",
        merged_s.as_str(),
        "--submit",
    ]);
    let jobs = submit_and_wait(&args, &conf_path, &job_dir);
    assert!(
        merged.join("manifest.json").is_file(),
        "the merge job wrote no data set\n{}",
        logs(&job_dir)
    );
    let all_logs = logs(&job_dir);
    for i in 0..3 {
        assert!(
            all_logs.contains(&format!("shard {i}/3 finished")),
            "{all_logs}"
        );
    }
    assert!(all_logs.contains("--- adl-gen-data-merge-"), "{all_logs}");

    // The same data set on one machine.
    let one = t.join("one");
    let one_s = one.display().to_string();
    let mut args = vec!["gen-data"];
    args.extend(flags);
    args.extend(["--out", one_s.as_str()]);
    let o = adl_command(&args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        adl_data::dataset::identity(&merged).unwrap(),
        adl_data::dataset::identity(&one).unwrap(),
        "the Slurm run's data set differs from the one-machine run's"
    );
    assert!(workspace().join("scenes").is_dir());

    // The figure as an array of 2 shards (one sequence each) and a merge job, against the same
    // figure on one machine: every file byte for byte.
    let (fig_dir, fig_merged, fig_one) = (t.join("fig-job"), t.join("fig"), t.join("fig-one"));
    let (fig_dir_s, fig_merged_s, fig_one_s) = (
        fig_dir.display().to_string(),
        fig_merged.display().to_string(),
        fig_one.display().to_string(),
    );
    let args = [
        "slurm",
        "figure",
        "--quick",
        "--shards",
        "2",
        "--cpus",
        "1",
        "--script-dir",
        fig_dir_s.as_str(),
        "--out",
        fig_merged_s.as_str(),
        "--submit",
    ];
    let figure_jobs = submit_and_wait(&args, &conf_path, &fig_dir);
    let fig_logs = logs(&fig_dir);
    for i in 0..2 {
        assert!(
            fig_logs.contains(&format!("shard {i}/2 finished: 1 of 2 sequences")),
            "{fig_logs}"
        );
    }
    assert!(fig_logs.contains("--- adl-figure-merge-"), "{fig_logs}");
    let o = adl_command(&["figure", "--quick", "--out", fig_one_s.as_str()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for file in [
        "figure.csv",
        "report.json",
        "trace.json",
        "figure.svg",
        "figure.png",
    ] {
        let merged = std::fs::read(fig_merged.join(file))
            .unwrap_or_else(|e| panic!("the merge job wrote no {file}: {e}\n{fig_logs}"));
        assert!(
            merged == std::fs::read(fig_one.join(file)).unwrap(),
            "{file} of the Slurm figure differs from the one-machine figure's"
        );
    }
    eprintln!(
        "slurm: daemons ready in {:.1} s, gen-data array + merge ran in {:.1} s, figure array + merge in {:.1} s, test {:.1} s in all",
        ready.as_secs_f64(),
        jobs.as_secs_f64(),
        figure_jobs.as_secs_f64(),
        started.elapsed().as_secs_f64()
    );
}

/// Every job log of a script directory, each under its file name.
fn logs(job_dir: &Path) -> String {
    std::fs::read_dir(job_dir.join("logs"))
        .map(|d| {
            let mut entries: Vec<_> = d.flatten().collect();
            entries.sort_by_key(|e| e.file_name());
            entries
                .iter()
                .map(|e| {
                    let text = std::fs::read_to_string(e.path()).unwrap_or_default();
                    format!("--- {}\n{text}", e.file_name().to_string_lossy())
                })
                .collect::<Vec<_>>()
                .join("\n")
        })
        .unwrap_or_default()
}

/// Run `adl ARGS` (an `adl slurm ... --submit`), then wait until the queue is empty; how long
/// the jobs took.
fn submit_and_wait(args: &[&str], conf_path: &Path, job_dir: &Path) -> Duration {
    let o = adl_command(args)
        .env("SLURM_CONF", conf_path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("submitted: array job "), "{stdout}");
    let queue_empty = || {
        output(
            Command::new(program("squeue"))
                .arg("-h")
                .env("SLURM_CONF", conf_path),
        )
        .trim()
        .is_empty()
    };
    let start = Instant::now();
    while !queue_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "jobs still queued after 300 s\n{}",
            logs(job_dir)
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    start.elapsed()
}

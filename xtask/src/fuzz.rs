//! `cargo xtask fuzz`: coverage-guided fuzzing of every input format with libFuzzer, on the
//! stable toolchain.
//!
//! The fuzz targets are functions of `crates/adl-fuzz`; its binary (feature `libfuzzer`) links
//! libFuzzer (the `libfuzzer-sys` crate, which compiles it with the machine's C++ compiler).
//! Coverage comes from LLVM's SanitizerCoverage pass, which stable rustc runs on request
//! (`-C passes=sancov-module` and `-C llvm-args=-sanitizer-coverage-*`; no `-Z` flag). The
//! flags reach only the workspace's own crates: this program is cargo's
//! `RUSTC_WORKSPACE_WRAPPER`, and when called as the wrapper it adds them to the rustc command
//! of a workspace library or binary. Dependencies (rapier, burn, HiGHS, serde, ...) build
//! exactly as in an ordinary build, so the fuzz build shares them in the ordinary target
//! directory; a wrapped workspace crate gets its own file names there (cargo hashes the
//! wrapper into them), so the ordinary build's files stay as they are.
//!
//! `cargo xtask fuzz TARGET --time S` runs one target for S seconds of libFuzzer;
//! `--all` runs every target in turn; `--list` lists them; `--run FILE...` runs the target once
//! on each file (a crash's input, say).
//!
//! `--runs N` (and `--ci`, every target with its committed number of runs, which `cargo xtask
//! test` runs) is the deterministic mode: N inputs instead of a time, libFuzzer's `-seed` fixed,
//! one process, `-reload=0`, starting from the seeds and regressions only into a fresh
//! `ci-corpus/` (the kept corpus is neither read nor written), rayon on one thread (8-bit edge
//! counters are not atomic), no address-space randomization (`setarch -R`), libFuzzer's
//! comparison tracing and hit counts not used (`-use_cmp=0 -use_counters=0`: a hash map's
//! random seed shows in both) and the inputs' files in a scratch directory with the same
//! relative path on every machine (a message quoting it has the same length). What it explores, and so whether it fails, is a function of the commit; each
//! target's line ends with a hash of the corpus it ended with, to compare two runs. Per target, under `<target>/fuzz/<name>/`: `seeds/`
//! (written by the binary from the committed examples, plus `crates/adl-fuzz/regressions/`),
//! `corpus/` (what libFuzzer keeps, reused by the next run), `artifacts/` (a crash, a timeout or
//! an out-of-memory input) and `log.txt`. Each input is bounded: `-timeout` seconds (a hang is
//! a failure), `-rss_limit_mb`, and the binary's allocator aborts on one allocation over
//! 64 MiB.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

use crate::python::target_dir;
use crate::workspace_root;

/// Set in the environment of the fuzz build: the wrapped rustc invocations instrument.
const WRAPPER_ENV: &str = "ADL_XTASK_RUSTC_WRAPPER";

/// The targets (the names of `adl_fuzz::TARGETS`) with the largest input each may grow to,
/// bytes (at least its largest seed), and the inputs `--ci` runs (seeds included; about 5 s of
/// each target on 2 busy cores, the whole step about 2 minutes with the instrumented build).
const TARGETS: [(&str, usize, u64); 11] = [
    ("scene-toml", 4096, 2000),
    ("part-toml", 4096, 2000),
    ("problem-json", 8192, 2500),
    ("task-list", 8192, 2000),
    ("library", 8192, 2000),
    ("own-data", 16384, 2000),
    ("model-config", 8192, 2000),
    ("model-weights", 65536, 2000),
    ("model-metrics", 65536, 5000),
    ("session-lines", 4096, 1000),
    ("session-state", 32768, 5000),
];
/// libFuzzer's `-seed` of the deterministic runs (`--runs`, `--ci`) and the default of `--seed`.
const SEED: u64 = 1;

/// Seconds one input may take before libFuzzer calls it a hang.
const TIMEOUT_S: u32 = 10;
/// Resident memory at which libFuzzer calls an input out of memory, MiB.
const RSS_LIMIT_MB: u32 = 2048;

/// SanitizerCoverage as cargo-fuzz asks for it: 8-bit edge counters with their PC table (what
/// libFuzzer counts as coverage) and comparison tracing (what lets it guess magic values).
const INSTRUMENT: [&str; 6] = [
    "-Cpasses=sancov-module",
    "-Cllvm-args=-sanitizer-coverage-level=4",
    "-Cllvm-args=-sanitizer-coverage-inline-8bit-counters",
    "-Cllvm-args=-sanitizer-coverage-pc-table",
    "-Cllvm-args=-sanitizer-coverage-trace-compares",
    "--cfg=fuzzing",
];

/// When this program runs as cargo's workspace wrapper of rustc: run rustc, with the
/// instrumentation for a library or binary of ours (not a build script or proc-macro, which run
/// at build time without libFuzzer). `None` when it is not the wrapper.
pub fn as_rustc_wrapper() -> Option<ExitCode> {
    std::env::var_os(WRAPPER_ENV)?;
    let mut args = std::env::args_os().skip(1);
    let rustc = args.next()?;
    let args: Vec<std::ffi::OsString> = args.collect();
    let text: Vec<String> = args
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    let value_of = |flag: &str| {
        text.iter()
            .position(|a| a == flag)
            .and_then(|i| text.get(i + 1))
            .map(String::as_str)
    };
    let instrument = value_of("--crate-name").is_some_and(|n| n != "build_script_build")
        && value_of("--crate-type") != Some("proc-macro");
    let mut command = Command::new(rustc);
    command.args(&args);
    if instrument {
        command.args(INSTRUMENT);
    }
    Some(match command.status() {
        Ok(s) if s.success() => ExitCode::SUCCESS,
        Ok(s) => ExitCode::from(s.code().unwrap_or(1).clamp(1, 255) as u8),
        Err(e) => {
            eprintln!("xtask: cannot run rustc: {e}");
            ExitCode::FAILURE
        }
    })
}

/// What one libFuzzer run did, read from its log.
#[derive(Default)]
struct Stats {
    runs: u64,
    cov: u64,
    features: u64,
    corpus: u64,
    counters: u64,
    peak_rss_mb: u64,
}

fn stats(log: &str) -> Stats {
    let mut s = Stats::default();
    let number_after = |line: &str, key: &str| -> Option<u64> {
        let rest = &line[line.find(key)? + key.len()..];
        rest.split_whitespace().next()?.parse().ok()
    };
    for line in log.lines() {
        if let Some(v) = number_after(line, "stat::number_of_executed_units:") {
            s.runs = v;
        }
        if let Some(v) = number_after(line, "stat::peak_rss_mb:") {
            s.peak_rss_mb = v;
        }
        if line.starts_with('#') {
            if let Some(v) = number_after(line, "cov:") {
                s.cov = v;
            }
            if let Some(v) = number_after(line, "ft:") {
                s.features = v;
            }
            // "corp: 65/27Kb": inputs / bytes.
            if let Some(v) = line
                .split("corp:")
                .nth(1)
                .and_then(|r| r.trim_start().split('/').next())
                .and_then(|v| v.parse().ok())
            {
                s.corpus = v;
            }
        }
        if line.contains("inline 8-bit counters") {
            // "INFO: Loaded 1 modules   (123456 inline 8-bit counters): ..."
            if let Some(v) = line
                .split('(')
                .nth(1)
                .and_then(|r| r.split_whitespace().next())
                .and_then(|v| v.parse().ok())
            {
                s.counters = v;
            }
        }
    }
    s
}

struct Options {
    targets: Vec<&'static str>,
    time_s: u64,
    seed: u64,
    run_files: Vec<PathBuf>,
    /// Deterministic mode: the inputs of each target (`--runs N`, or `--ci`: each its own).
    runs: Option<Runs>,
}

#[derive(Clone, Copy)]
enum Runs {
    Each(u64),
    Committed,
}

fn usage() -> String {
    let names: Vec<&str> = TARGETS.iter().map(|t| t.0).collect();
    format!(
        "usage: cargo xtask fuzz (TARGET | --all) [--time S | --runs N] [--seed N] [--run FILE...] | --ci | --list\n\
         targets: {}",
        names.join(", ")
    )
}

fn parse(args: &[String]) -> Result<Option<Options>, String> {
    let mut options = Options {
        targets: Vec::new(),
        time_s: 60,
        seed: SEED,
        run_files: Vec::new(),
        runs: None,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |flag: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value\n{}", usage()))
        };
        match a.as_str() {
            "--list" => {
                for (name, _, _) in TARGETS {
                    println!("{name}");
                }
                return Ok(None);
            }
            "-h" | "--help" => {
                println!("{}", usage());
                return Ok(None);
            }
            "--all" => options.targets = TARGETS.iter().map(|t| t.0).collect(),
            "--ci" => {
                options.targets = TARGETS.iter().map(|t| t.0).collect();
                options.runs = Some(Runs::Committed);
            }
            "--runs" => {
                let v = value("--runs")?;
                let n =
                    v.parse().ok().filter(|n| *n > 0).ok_or_else(|| {
                        format!("--runs {v:?} is not a positive number of inputs")
                    })?;
                options.runs = Some(Runs::Each(n));
            }
            "--time" => {
                let v = value("--time")?;
                options.time_s = v
                    .parse()
                    .map_err(|_| format!("--time {v:?} is not a number of seconds"))?;
            }
            "--seed" => {
                let v = value("--seed")?;
                options.seed = v
                    .parse()
                    .map_err(|_| format!("--seed {v:?} is not a number"))?;
            }
            "--run" => {
                options.run_files.extend(it.by_ref().map(PathBuf::from));
            }
            name => match TARGETS.iter().find(|t| t.0 == name) {
                Some(t) => options.targets.push(t.0),
                None => return Err(format!("unknown fuzz target {name:?}\n{}", usage())),
            },
        }
    }
    if options.targets.is_empty() {
        return Err(usage());
    }
    if matches!(options.runs, Some(Runs::Committed)) {
        options.seed = SEED;
    }
    if options.time_s == 0 {
        return Err("--time must be at least 1 second".into());
    }
    Ok(Some(options))
}

/// Build the instrumented fuzzing binary (cargo's progress shows when it compiles, see the
/// `build` module); returns its path.
fn build() -> Result<PathBuf, String> {
    let me = std::env::current_exe().map_err(|e| format!("cannot find xtask itself: {e}"))?;
    let start = Instant::now();
    crate::build::run(
        Command::new(crate::build::cargo_program())
            .args([
                "build",
                "--package",
                "adl-fuzz",
                "--features",
                "libfuzzer",
                "--bin",
                "adl-fuzz",
            ])
            .env("RUSTC_WORKSPACE_WRAPPER", &me)
            .env(WRAPPER_ENV, "1"),
        "building the fuzz targets",
        false,
    )?;
    eprintln!("xtask: fuzz build: {:.1} s", start.elapsed().as_secs_f64());
    Ok(target_dir().join("debug").join("adl-fuzz"))
}

/// Run the fuzzing binary; returns the path of its log and whether it finished cleanly.
fn libfuzzer(
    binary: &Path,
    target: &str,
    dir: &Path,
    args: &[String],
    deterministic: bool,
) -> Result<(PathBuf, bool), String> {
    for sub in ["corpus", "artifacts", "scratch", "ci-corpus"] {
        std::fs::create_dir_all(dir.join(sub))
            .map_err(|e| format!("cannot create {}: {e}", dir.join(sub).display()))?;
    }
    let seeds = dir.join("seeds");
    let _ = std::fs::remove_dir_all(&seeds);
    let log = dir.join("log.txt");
    let log_file =
        std::fs::File::create(&log).map_err(|e| format!("cannot write {}: {e}", log.display()))?;
    // The scratch directory by a relative path, the same on every machine (see the module
    // documentation); one thread of rayon.
    // Deterministic: without address-space randomization (`setarch -R`, util-linux) when it is
    // there, so that a hash seeded from an address is the same in every run.
    let no_aslr = deterministic && crate::on_path("setarch");
    let mut command = if no_aslr {
        let mut c = Command::new("setarch");
        c.arg("-R").arg(binary);
        c
    } else {
        Command::new(binary)
    };
    let status = command
        .args(args)
        .env("ADL_FUZZ_TARGET", target)
        .env("ADL_FUZZ_SEEDS", &seeds)
        .env("ADL_FUZZ_SCRATCH", "scratch")
        .env("RAYON_NUM_THREADS", "1")
        .current_dir(dir)
        .stdout(log_file.try_clone().map_err(|e| e.to_string())?)
        .stderr(log_file)
        .status()
        .map_err(|e| format!("cannot run {}: {e}", binary.display()))?;
    let _ = std::fs::remove_dir_all(dir.join("scratch"));
    Ok((log, status.success()))
}

/// FNV-1a (64 bits) of the sorted names of the files in `dir`: libFuzzer names a corpus file by
/// the SHA-1 of its bytes, so equal hashes are equal corpora.
fn corpus_hash(dir: &Path) -> u64 {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for name in names {
        for b in name.bytes().chain([b'\n']) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// `cargo xtask test`'s fuzzing step: `cargo xtask fuzz --ci`.
pub fn ci() -> Result<(), String> {
    let start = Instant::now();
    let result = run(&["--ci".to_string()]);
    eprintln!(
        "xtask: fuzz --ci (build included): {:.1} s",
        start.elapsed().as_secs_f64()
    );
    result
}

/// `cargo xtask fuzz ...`.
pub fn run(args: &[String]) -> Result<(), String> {
    let Some(options) = parse(args)? else {
        return Ok(());
    };
    let binary = build()?;
    let root = workspace_root();
    let mut rows = Vec::new();
    let mut failed = Vec::new();
    for target in &options.targets {
        let (_, max_len, ci_runs) = TARGETS
            .iter()
            .find(|t| t.0 == *target)
            .copied()
            .unwrap_or((target, 4096, 1000));
        let runs = options.runs.map(|r| match r {
            Runs::Each(n) => n,
            Runs::Committed => ci_runs,
        });
        let dir = target_dir().join("fuzz").join(target);
        let regressions = root.join("crates/adl-fuzz/regressions").join(target);
        let mut lf: Vec<String> = vec![
            format!("-timeout={TIMEOUT_S}"),
            format!("-rss_limit_mb={RSS_LIMIT_MB}"),
            format!("-max_len={max_len}"),
            format!("-artifact_prefix={}/", dir.join("artifacts").display()),
            "-print_final_stats=1".into(),
        ];
        if !options.run_files.is_empty() {
            lf.extend(options.run_files.iter().map(|f| f.display().to_string()));
        } else if let Some(runs) = runs {
            let fresh = dir.join("ci-corpus");
            let _ = std::fs::remove_dir_all(&fresh);
            lf.push(format!("-runs={runs}"));
            lf.push(format!("-seed={}", options.seed));
            lf.push("-reload=0".into());
            lf.push("-use_cmp=0".into());
            lf.push("-use_counters=0".into());
            lf.push(fresh.display().to_string());
            lf.push(dir.join("seeds").display().to_string());
            if regressions.is_dir() {
                lf.push(regressions.display().to_string());
            }
        } else {
            lf.push(format!("-max_total_time={}", options.time_s));
            lf.push(format!("-seed={}", options.seed));
            lf.push(dir.join("corpus").display().to_string());
            lf.push(dir.join("seeds").display().to_string());
            if regressions.is_dir() {
                lf.push(regressions.display().to_string());
            }
        }
        let start = Instant::now();
        match runs {
            Some(n) => eprintln!("xtask: fuzz {target}: {n} runs, seed {}", options.seed),
            None => eprintln!("xtask: fuzz {target}: {} s", options.time_s),
        }
        let (log, ok) = libfuzzer(&binary, target, &dir, &lf, runs.is_some())?;
        let seconds = start.elapsed().as_secs_f64();
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        let s = stats(&text);
        let outcome = if ok {
            "no crash, hang or out-of-memory".to_string()
        } else {
            let tail: Vec<&str> = text.lines().rev().take(40).collect();
            for line in tail.iter().rev() {
                eprintln!("  {line}");
            }
            failed.push(target.to_string());
            format!(
                "FAILED (log {}, inputs in {})",
                log.display(),
                dir.join("artifacts").display()
            )
        };
        let hash = match runs {
            Some(_) => format!("  corpus hash {:016x}", corpus_hash(&dir.join("ci-corpus"))),
            None => String::new(),
        };
        let row = format!(
            "{target:<14} {:>10} runs {:>6.1} s  cov {:>6} of {:>6} edges  ft {:>7}  corpus {:>5}  rss {:>4} MiB{hash}  {outcome}",
            s.runs, seconds, s.cov, s.counters, s.features, s.corpus, s.peak_rss_mb
        );
        eprintln!("xtask: {row}");
        rows.push(row);
    }
    if rows.len() > 1 {
        eprintln!("xtask: fuzz summary");
        for row in &rows {
            eprintln!("  {row}");
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "fuzzing found inputs that break {}",
            failed.join(", ")
        ))
    }
}

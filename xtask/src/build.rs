//! Builds that say what they are doing: cargo's own progress while it compiles, a note when a
//! first build starts, and nothing at all when there is nothing to build.
//!
//! A forwarded command (`cargo xtask figure`, ...) used to be `cargo run --quiet`: right for
//! every run after the first, which builds nothing, but a fresh machine's first build (rapier,
//! burn and HiGHS among about 250 crates: 15-25 minutes on 2 cores) then printed nothing at all.
//! Now every build step runs as its own cargo command without `--quiet`, and [`Relay`] reads
//! cargo's stderr as it comes: while cargo says only that nothing needed building (its
//! `Finished` line, `cargo test --no-run`'s `Executable` lines, or that it waits for a lock
//! another cargo holds), nothing is shown; from cargo's first other line on (`Compiling`,
//! `Downloading`, a warning, an error) everything cargo writes is passed on as it wrote it,
//! the lines held back first. Whether anything is built is thus decided by cargo itself, not
//! guessed from file times, and costs nothing on a warm tree: the build step is the check (the
//! forwarded binary is then run directly, at the path cargo's build messages name, where
//! `cargo run` would have checked again).
//!
//! When cargo starts compiling one of the [`FOUNDATIONS`] (which a first build, a new
//! toolchain or a cleaned target directory compiles in its first seconds, and after which it
//! compiles rapier, burn and HiGHS), xtask prints [`FIRST_BUILD_NOTE`] once per run.
//!
//! On a terminal cargo draws a progress bar, but its stderr is a pipe here, so xtask asks for
//! the bar (`CARGO_TERM_PROGRESS_WHEN=always` with the terminal's width) and for colour
//! (`CARGO_TERM_COLOR=always`), unless the environment sets them already. Elsewhere (a log, CI)
//! cargo writes one `Compiling` line per crate. Everything goes to stderr: stdout belongs to
//! the forwarded command (`plan --json`, `session`).

use std::io::{IsTerminal, Read, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::workspace_root;

/// Crates below every one of adl's heavy dependencies (`rapier3d`, `burn` and `highs-sys` all
/// depend on both, through their proc-macros and bindgen) and with no dependencies of their own
/// to wait for, so that a build from nothing compiles them in its first seconds. When cargo
/// compiles one of them it compiles everything above them too: rapier, burn and HiGHS.
/// (`foundations_are_below_rapier_burn_and_highs` checks this against `cargo tree`.)
pub(crate) const FOUNDATIONS: [&str; 2] = ["unicode-ident", "proc-macro2"];

/// Printed once, when cargo starts compiling one of the [`FOUNDATIONS`].
pub(crate) const FIRST_BUILD_NOTE: &str = "a first build compiles rapier, burn and HiGHS (C++) \
     among about 250 crates and takes about 15-25 minutes on 2 cores; cargo's progress follows, \
     and later runs start in seconds";

/// Whether this run printed [`FIRST_BUILD_NOTE`] already (`cargo xtask test` builds three times).
static NOTED: AtomicBool = AtomicBool::new(false);

/// What xtask shows of cargo's stderr (see the module documentation). Fed the bytes as they
/// come; works on segments, each ended by `\n` or by the `\r` after which cargo redraws its
/// progress bar.
pub(crate) struct Relay<'a> {
    /// Whether the note was printed (shared by every build of one run).
    noted: &'a AtomicBool,
    /// Whether cargo wrote anything but "nothing to build": from then on every byte is passed on.
    passing: bool,
    /// Whether the output is a terminal (the note then first erases cargo's progress bar).
    terminal: bool,
    /// The complete segments held back while not passing.
    held: Vec<u8>,
    /// The segment being received (not yet ended by `\n` or `\r`).
    partial: Vec<u8>,
}

impl<'a> Relay<'a> {
    pub(crate) fn new(terminal: bool, noted: &'a AtomicBool) -> Self {
        Relay {
            noted,
            passing: false,
            terminal,
            held: Vec::new(),
            partial: Vec::new(),
        }
    }

    /// Take the next bytes cargo wrote; pass on what is to be shown.
    pub(crate) fn feed(&mut self, bytes: &[u8], out: &mut dyn Write) -> std::io::Result<()> {
        for &b in bytes {
            self.partial.push(b);
            if b == b'\n' || b == b'\r' {
                let segment = std::mem::take(&mut self.partial);
                self.segment(&segment, out)?;
            }
        }
        out.flush()
    }

    fn segment(&mut self, segment: &[u8], out: &mut dyn Write) -> std::io::Result<()> {
        let text = plain(segment);
        if !self.passing {
            if says_nothing_was_built(&text) {
                self.held.extend_from_slice(segment);
                return Ok(());
            }
            self.passing = true;
            out.write_all(&std::mem::take(&mut self.held))?;
        }
        if compiles_a_foundation(&text) && !self.noted.swap(true, Ordering::Relaxed) {
            if self.terminal {
                // The cursor is at the start of cargo's progress bar: erase it first.
                out.write_all(b"\r\x1b[K")?;
            }
            writeln!(out, "xtask: {FIRST_BUILD_NOTE}")?;
        }
        out.write_all(segment)
    }

    /// Cargo exited (`success`: with status 0): pass on the rest. What was held back (cargo's
    /// `Finished` line) is dropped after a success and shown after a failure.
    pub(crate) fn finish(&mut self, success: bool, out: &mut dyn Write) -> std::io::Result<()> {
        let partial = std::mem::take(&mut self.partial);
        if !self.passing && !success {
            out.write_all(&std::mem::take(&mut self.held))?;
        }
        if self.passing || !success {
            out.write_all(&partial)?;
        }
        out.flush()
    }
}

/// `segment` without its terminal escape sequences (colours, cursor moves, OSC titles) and
/// surrounding whitespace.
fn plain(segment: &[u8]) -> String {
    let text = String::from_utf8_lossy(segment);
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c != '\x1b' {
            out.push(c);
            continue;
        }
        match chars.next() {
            // CSI: parameters, then one final byte in '@'..='~'.
            Some('[') => {
                for c in chars.by_ref() {
                    if ('@'..='~').contains(&c) {
                        break;
                    }
                }
            }
            // OSC: up to BEL or ESC '\'.
            Some(']') => {
                while let Some(c) = chars.next() {
                    if c == '\x07' {
                        break;
                    }
                    if c == '\x1b' && chars.peek() == Some(&'\\') {
                        chars.next();
                        break;
                    }
                }
            }
            _ => {}
        }
    }
    out.trim().to_string()
}

/// Whether a segment (escapes stripped) is one cargo writes when it has nothing to build: its
/// `Finished` line, `cargo test --no-run`'s `Executable` lines, its progress bar (drawn when
/// checking takes over half a second), or that it waits for a lock another cargo holds (which
/// `--quiet` hid too; shown if a build follows).
fn says_nothing_was_built(text: &str) -> bool {
    text.is_empty()
        || [
            "Finished ",
            "Executable ",
            "Building [",
            "Blocking waiting for file lock",
        ]
        .iter()
        .any(|p| text.starts_with(p))
}

/// Whether a segment is cargo's `Compiling <crate> v<version>` of one of the [`FOUNDATIONS`].
fn compiles_a_foundation(text: &str) -> bool {
    text.strip_prefix("Compiling ")
        .and_then(|rest| rest.split_whitespace().next())
        .is_some_and(|name| FOUNDATIONS.contains(&name))
}

/// The terminal's width in columns: `$COLUMNS`, else `stty size` on `/dev/tty`, else 80.
fn columns() -> usize {
    let from_env = std::env::var("COLUMNS").ok().and_then(|c| c.parse().ok());
    let from_stty = || {
        let tty = std::fs::File::open("/dev/tty").ok()?;
        let out = Command::new("stty")
            .arg("size")
            .stdin(tty)
            .stderr(Stdio::null())
            .output()
            .ok()?;
        // "rows columns"
        String::from_utf8(out.stdout)
            .ok()?
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()
    };
    from_env
        .or_else(from_stty)
        .filter(|c: &usize| *c > 0)
        .unwrap_or(80)
}

/// Run the cargo build `command` (its arguments and environment set, `--quiet` not among
/// them) with its stderr shown through a [`Relay`]; `what` names it in errors. Returns what
/// cargo wrote to stdout when `capture_stdout` (its JSON messages, say), else sends it to
/// stderr with the rest.
pub(crate) fn run(
    command: &mut Command,
    what: &str,
    capture_stdout: bool,
) -> Result<String, String> {
    let terminal =
        std::io::stderr().is_terminal() && std::env::var("TERM").map_or(true, |t| t != "dumb");
    if terminal {
        if std::env::var_os("CARGO_TERM_COLOR").is_none() {
            command.env("CARGO_TERM_COLOR", "always");
        }
        if std::env::var_os("CARGO_TERM_PROGRESS_WHEN").is_none() {
            command.env("CARGO_TERM_PROGRESS_WHEN", "always");
            if std::env::var_os("CARGO_TERM_PROGRESS_WIDTH").is_none() {
                command.env("CARGO_TERM_PROGRESS_WIDTH", columns().to_string());
            }
        }
    }
    command
        .current_dir(workspace_root())
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .stdout(if capture_stdout {
            Stdio::piped()
        } else {
            Stdio::from(std::io::stderr())
        });
    let mut child = command
        .spawn()
        .map_err(|e| format!("{what}: cannot run cargo: {e}"))?;
    let stdout = child.stdout.take().map(|mut pipe| {
        std::thread::spawn(move || {
            let mut text = String::new();
            pipe.read_to_string(&mut text).map(|_| text)
        })
    });
    let mut relay = Relay::new(terminal, &NOTED);
    let mut err = std::io::stderr();
    if let Some(mut pipe) = child.stderr.take() {
        let mut buf = [0u8; 8192];
        loop {
            match pipe.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => relay
                    .feed(&buf[..n], &mut err)
                    .map_err(|e| format!("{what}: cannot write to stderr: {e}"))?,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(format!("{what}: cannot read cargo's output: {e}")),
            }
        }
    }
    let status = child
        .wait()
        .map_err(|e| format!("{what}: cannot wait for cargo: {e}"))?;
    relay
        .finish(status.success(), &mut err)
        .map_err(|e| format!("{what}: cannot write to stderr: {e}"))?;
    let stdout = match stdout {
        Some(reader) => reader
            .join()
            .map_err(|_| format!("{what}: reading cargo's output failed"))?
            .map_err(|e| format!("{what}: cannot read cargo's output: {e}"))?,
        None => String::new(),
    };
    if status.success() {
        Ok(stdout)
    } else {
        // Cargo already printed its error; only pass the failure on.
        Err(format!("{what} failed ({status})"))
    }
}

/// The cargo program (`$CARGO`, which `cargo xtask` sets, else `cargo` on the path).
pub(crate) fn cargo_program() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string())
}

/// Build the `adl` binary (the workspace's single profile) if anything changed; returns its
/// path as cargo names it.
pub(crate) fn adl() -> Result<PathBuf, String> {
    let json = run(
        Command::new(cargo_program()).args([
            "build",
            "--package",
            "adl-cli",
            "--bin",
            "adl",
            "--message-format=json-render-diagnostics",
        ]),
        "cargo build adl",
        true,
    )?;
    executable(&json).ok_or_else(|| "cargo built adl but its messages name no executable".into())
}

/// Build the test targets of `cargo test <args>` (`--no-run`) if anything changed, so that a
/// first build says what it is; the tests are then run by the caller's own `cargo test`.
pub(crate) fn test_targets(args: &[&str], extra: &[String]) -> Result<(), String> {
    // The arguments after `--` are the test binaries' own.
    let extra: Vec<&String> = extra.iter().take_while(|a| *a != "--").collect();
    run(
        Command::new(cargo_program())
            .args(["test", "--no-run"])
            .args(args)
            .args(extra),
        "cargo test --no-run",
        false,
    )
    .map(|_| ())
}

/// The path of the last `compiler-artifact` message in cargo's JSON messages that names an
/// executable.
fn executable(json: &str) -> Option<PathBuf> {
    const KEY: &str = "\"executable\":\"";
    json.lines()
        .filter(|line| line.contains("\"reason\":\"compiler-artifact\""))
        .filter_map(|line| json_string(&line[line.find(KEY)? + KEY.len()..]))
        .next_back()
        .map(PathBuf::from)
}

/// The JSON string that starts at `text` (after its opening quote), unescaped; `None` if it
/// does not end or holds an escape that is not JSON's.
fn json_string(text: &str) -> Option<String> {
    let mut out = String::new();
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        match c {
            '"' => return Some(out),
            '\\' => out.push(match chars.next()? {
                '"' => '"',
                '\\' => '\\',
                '/' => '/',
                'b' => '\u{8}',
                'f' => '\u{c}',
                'n' => '\n',
                'r' => '\r',
                't' => '\t',
                'u' => {
                    let hex: String = chars.by_ref().take(4).collect();
                    char::from_u32(u32::from_str_radix(&hex, 16).ok()?)?
                }
                _ => return None,
            }),
            c => out.push(c),
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What a relay shows of `chunks` (cargo's stderr, in the pieces it arrived in) when cargo
    /// exits with `success`.
    fn shown(chunks: &[&str], success: bool) -> String {
        shown_noting(chunks, success, &AtomicBool::new(false))
    }

    fn shown_noting(chunks: &[&str], success: bool, noted: &AtomicBool) -> String {
        let mut relay = Relay::new(false, noted);
        let mut out = Vec::new();
        for chunk in chunks {
            relay.feed(chunk.as_bytes(), &mut out).unwrap();
        }
        relay.finish(success, &mut out).unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn a_build_with_nothing_to_do_shows_nothing() {
        let finished = "    Finished `dev` profile [optimized + debuginfo] target(s) in 0.31s\n";
        assert_eq!(shown(&[finished], true), "");
        // With colour and the progress bar cargo draws when checking takes a while.
        let coloured = "\x1b[1m\x1b[96m    Building\x1b[0m [=====> ] 590/612: adl\r\x1b[K\
                        \x1b[1m\x1b[92m    Finished\x1b[0m `dev` profile in 0.8s\n";
        assert_eq!(shown(&[coloured], true), "");
        // Waiting for another cargo's lock, as on a shared machine.
        let blocked = format!("    Blocking waiting for file lock on package cache\n{finished}");
        assert_eq!(shown(&[&blocked], true), "");
        // `cargo test --no-run` names its test binaries.
        let no_run = format!(
            "{finished}  Executable unittests src/lib.rs (target/debug/deps/adl_sim-0a1b)\n"
        );
        assert_eq!(shown(&[&no_run], true), "");
    }

    #[test]
    fn a_failed_build_shows_everything_it_held_back() {
        let held = "    Finished `dev` profile in 0.3s\n";
        assert_eq!(shown(&[held, "partial"], false), format!("{held}partial"));
    }

    #[test]
    fn a_small_rebuild_shows_cargo_as_it_wrote_it_without_the_note() {
        let lines = [
            "    Blocking waiting for file lock on build directory\n",
            "   Compiling adl-cli v0.1.0 (/work/adl/crates/adl-cli)\n",
            "    Building [======>  ] 611/612: adl(bin)\r",
            "    Finished `dev` profile in 41.2s\n",
        ];
        assert_eq!(shown(&lines, true), lines.concat());
    }

    #[test]
    fn a_first_build_shows_the_note_once_before_its_first_foundation() {
        // Segments split across reads, as a pipe delivers them.
        let chunks = [
            "    Updating crates.io index\n Downloading crates ...\n  Downloaded unicode-",
            "ident v1.0.27\n",
            "   Compiling unicode-ident v1.0.27\n   Compiling proc-macro2 v1.0.107\n",
            "   Compiling quote v1.0.47\n",
        ];
        let noted = AtomicBool::new(false);
        let out = shown_noting(&chunks, true, &noted);
        let note = format!("xtask: {FIRST_BUILD_NOTE}\n");
        assert!(noted.load(Ordering::Relaxed));
        assert_eq!(out.matches(&note).count(), 1, "{out}");
        assert_eq!(
            out.replace(&note, ""),
            chunks.concat(),
            "cargo's bytes pass unchanged"
        );
        let at = |text: &str| out.find(text).unwrap();
        assert!(at(&note) < at("Compiling unicode-ident"), "{out}");
        assert!(at("Downloaded unicode-ident") < at(&note), "{out}");
        // A second build of the same run (the test step, then the fuzz build) does not repeat it.
        let again = shown_noting(&chunks[2..], true, &noted);
        assert_eq!(again, chunks[2..].concat());
    }

    #[test]
    fn escapes_are_no_part_of_the_text() {
        assert_eq!(
            plain(b"\x1b[1m\x1b[92m   Compiling\x1b[0m serde v1.0\n"),
            "Compiling serde v1.0"
        );
        assert_eq!(plain(b"\x1b]9;4;1;50\x07 Finished x\r"), "Finished x");
        assert!(compiles_a_foundation("Compiling proc-macro2 v1.0.107"));
        assert!(!compiles_a_foundation(
            "Compiling proc-macro2-diagnostics v0.10"
        ));
        assert!(!compiles_a_foundation("Compiling adl-cli v0.1.0 (/x)"));
    }

    #[test]
    fn the_executable_is_read_from_cargos_messages() {
        let json = concat!(
            r#"{"reason":"compiler-artifact","target":{"name":"adl_cli"},"executable":null,"fresh":true}"#,
            "\n",
            r#"{"reason":"compiler-artifact","target":{"name":"adl"},"executable":"/w/a \"b\"\\c/target/debug/adl","fresh":true}"#,
            "\n",
            r#"{"reason":"build-finished","success":true}"#,
            "\n"
        );
        assert_eq!(
            executable(json),
            Some(PathBuf::from(r#"/w/a "b"\c/target/debug/adl"#))
        );
        assert_eq!(
            executable(r#"{"reason":"build-finished","success":true}"#),
            None
        );
        assert_eq!(json_string(r#"caf\u00e9" rest"#).as_deref(), Some("café"));
        assert_eq!(json_string("no end"), None);
    }

    #[test]
    fn foundations_are_below_rapier_burn_and_highs() {
        // `cargo tree -i`: the crates of adl's build that depend on each foundation.
        for foundation in FOUNDATIONS {
            let out = Command::new(cargo_program())
                .args(["tree", "--locked", "-p", "adl-cli", "-e", "normal,build"])
                .args(["--prefix", "none", "-i", foundation])
                .current_dir(workspace_root())
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            let above = String::from_utf8(out.stdout).unwrap();
            for heavy in ["rapier3d", "burn", "highs-sys"] {
                assert!(
                    above.lines().any(|l| l.starts_with(&format!("{heavy} v"))),
                    "{heavy} does not depend on {foundation}"
                );
            }
            // No dependencies of its own to wait for but the other foundations.
            let below = Command::new(cargo_program())
                .args(["tree", "--locked", "-p", foundation, "-e", "normal,build"])
                .args(["--prefix", "none", "-f", "{p}"])
                .current_dir(workspace_root())
                .output()
                .unwrap();
            assert!(
                below.status.success(),
                "{}",
                String::from_utf8_lossy(&below.stderr)
            );
            let below = String::from_utf8(below.stdout).unwrap();
            for line in below.lines().skip(1) {
                let name = line.split_whitespace().next().unwrap_or("");
                assert!(FOUNDATIONS.contains(&name), "{foundation} waits for {line}");
            }
        }
    }
}

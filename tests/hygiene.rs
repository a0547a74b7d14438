//! Repository hygiene checks, run as ordinary tests: every Rust file opens with a `//!` line
//! saying what it is for, no test is marked ignored, and the architecture map names every crate
//! with the internal crates it may import, exactly those its manifest depends on.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            if name != "target" && !name.starts_with('.') {
                rust_files(&path, out);
            }
        } else if name.ends_with(".rs") {
            out.push(path);
        }
    }
}

fn all_rust_files() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["crates", "xtask", "tests"] {
        rust_files(&root().join(dir), &mut files);
    }
    assert!(files.len() > 10, "found only {} Rust files", files.len());
    files
}

#[test]
fn every_rust_file_starts_with_a_module_doc_line() {
    let offenders: Vec<String> = all_rust_files()
        .into_iter()
        .filter(|p| !std::fs::read_to_string(p).unwrap().starts_with("//!"))
        .map(|p| p.display().to_string())
        .collect();
    assert!(
        offenders.is_empty(),
        "files without a leading //! line: {offenders:?}"
    );
}

#[test]
fn no_test_is_ignored() {
    let marker = ["#[", "ignore"].concat();
    let offenders: Vec<String> = all_rust_files()
        .into_iter()
        .filter(|p| std::fs::read_to_string(p).unwrap().contains(&marker))
        .map(|p| p.display().to_string())
        .collect();
    assert!(offenders.is_empty(), "ignored tests in: {offenders:?}");
}

#[test]
fn architecture_map_names_every_crate() {
    let map = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    for entry in std::fs::read_dir(root().join("crates")).unwrap().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        assert!(
            map.contains(&format!("`{name}`")),
            "ARCHITECTURE.md does not describe crate `{name}`"
        );
    }
}

/// The internal (`adl-*`) crates a manifest's `[dependencies]` name.
fn internal_dependencies(manifest: &str) -> Vec<String> {
    let mut deps = Vec::new();
    let mut in_dependencies = false;
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            in_dependencies = line == "[dependencies]";
        } else if in_dependencies && let Some((key, _)) = line.split_once('=') {
            let key = key.trim();
            if key.starts_with("adl-") {
                deps.push(key.to_string());
            }
        }
    }
    deps.sort();
    deps
}

/// The internal crates named on the "May import" line of crate `name`'s section of the map.
fn allowed_imports(map: &str, name: &str) -> Vec<String> {
    let header = format!("### `{name}`");
    let section = map
        .split("\n### ")
        .find(|s| format!("### {s}").starts_with(&header))
        .unwrap_or_else(|| panic!("ARCHITECTURE.md has no section {header}"));
    let line = section
        .split("**May import:**")
        .nth(1)
        .unwrap_or_else(|| panic!("the section of {name} has no \"May import\" line"));
    // The line runs to the next bold field or the end of the section.
    let line = line.split("**").next().unwrap_or("");
    let mut names: Vec<String> = line
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|w| w.starts_with("adl-"))
        .map(String::from)
        .collect();
    names.sort();
    names.dedup();
    names
}

#[test]
fn architecture_map_lists_every_crates_internal_imports() {
    let map = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let mut checked = 0;
    for entry in std::fs::read_dir(root().join("crates")).unwrap().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let manifest = std::fs::read_to_string(entry.path().join("Cargo.toml")).unwrap();
        assert_eq!(
            internal_dependencies(&manifest),
            allowed_imports(&map, &name),
            "crate {name}: its Cargo.toml and the \"May import\" line of ARCHITECTURE.md disagree"
        );
        checked += 1;
    }
    assert!(checked >= 10, "only {checked} crates found");
    // The engines never depend on each other.
    let engines = [
        "adl-sim",
        "adl-lego",
        "adl-precond",
        "adl-planner",
        "adl-figures",
    ];
    for a in engines {
        for b in engines {
            assert!(
                !allowed_imports(&map, a).contains(&b.to_string()),
                "engine {a} imports engine {b}"
            );
        }
    }
}

/// `crate|features` of every crate in the normal and build dependencies of `package` (with
/// `features`, comma-separated, when not empty).
///
/// `--locked`, not `--offline`: `cargo tree` reads the manifest of every crate in the graph,
/// and on a machine whose cargo cache has only seen the ordinary build, the crates only
/// adl-py or the libFuzzer build use (numpy, arbitrary, ...) were never downloaded. Cargo
/// downloads exactly the versions `Cargo.lock` names (and fails rather than change it); where
/// they are all in the cache it makes no network request.
fn features_of(package: &str, features: &str) -> std::collections::BTreeMap<String, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let mut command = std::process::Command::new(cargo);
    command.args([
        "tree",
        "--locked",
        "-p",
        package,
        "-e",
        "normal,build",
        "--prefix",
        "none",
    ]);
    if !features.is_empty() {
        command.args(["--features", features]);
    }
    let out = command
        .args(["-f", "{p}|{f}"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "cargo tree -p {package} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter_map(|l| l.split_once('|'))
        .map(|(p, f)| (p.trim_end_matches(" (*)").trim().to_string(), f.to_string()))
        .filter(|(p, _)| !p.starts_with("adl-"))
        .collect()
}

/// The shared crates whose features differ between the two builds, as messages.
fn differing_features(
    (a, a_name): (&std::collections::BTreeMap<String, String>, &str),
    (b, b_name): (&std::collections::BTreeMap<String, String>, &str),
) -> Vec<String> {
    assert!(
        a.len() > 100 && b.len() > 100,
        "{} and {} crates",
        a.len(),
        b.len()
    );
    a.iter()
        .filter_map(|(p, f)| {
            b.get(p)
                .filter(|g| *g != f)
                .map(|g| format!("{p}: {a_name} {f:?}, {b_name} {g:?}"))
        })
        .collect()
}

#[test]
fn the_binary_and_the_python_package_ask_for_the_same_features_of_every_shared_crate() {
    // Otherwise maturin's build of adl-py rebuilds those crates and everything above them
    // (burn, rapier: minutes on 2 cores); crates/workspace-hack asks for the union.
    let (cli, py) = (features_of("adl-cli", ""), features_of("adl-py", ""));
    let differ = differing_features((&cli, "adl-cli"), (&py, "adl-py"));
    assert!(
        differ.is_empty(),
        "add these to crates/workspace-hack: {differ:?}"
    );
}

#[test]
fn the_fuzz_binary_asks_for_the_features_of_the_ordinary_build() {
    // `cargo xtask fuzz` instruments only the workspace's crates and shares every dependency
    // with the ordinary build in the same target directory; a differing feature (libFuzzer's
    // cc asks for `parallel`) would build HiGHS, burn and rapier a second time.
    let cli = features_of("adl-cli", "");
    let fuzz = features_of("adl-fuzz", "libfuzzer");
    let differ = differing_features((&cli, "adl-cli"), (&fuzz, "adl-fuzz"));
    assert!(
        differ.is_empty(),
        "add these to crates/workspace-hack: {differ:?}"
    );
}

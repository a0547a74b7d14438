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

/// `crate|features` of every crate in the normal and build dependencies of `package`.
fn features_of(package: &str) -> std::collections::BTreeMap<String, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let out = std::process::Command::new(cargo)
        .args([
            "tree",
            "--offline",
            "-p",
            package,
            "-e",
            "normal,build",
            "--prefix",
            "none",
        ])
        .args(["-f", "{p}|{f}"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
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

#[test]
fn the_binary_and_the_python_package_ask_for_the_same_features_of_every_shared_crate() {
    // Otherwise maturin's build of adl-py rebuilds those crates and everything above them
    // (burn, rapier: minutes on 2 cores); crates/workspace-hack asks for the union.
    let (cli, py) = (features_of("adl-cli"), features_of("adl-py"));
    let differ: Vec<String> = cli
        .iter()
        .filter_map(|(p, f)| {
            py.get(p)
                .filter(|g| *g != f)
                .map(|g| format!("{p}: adl-cli {f:?}, adl-py {g:?}"))
        })
        .collect();
    assert!(
        cli.len() > 100 && py.len() > 100,
        "{} and {} crates",
        cli.len(),
        py.len()
    );
    assert!(
        differ.is_empty(),
        "add these to crates/workspace-hack: {differ:?}"
    );
}

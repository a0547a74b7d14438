//! The targets over their seeds, and over the input of every bug fuzzing found
//! (`regressions/<target>/<bug>`, named after the bug; each also has a test of its own in the
//! crate that had it).

use super::*;

#[test]
fn every_target_keeps_its_property_on_its_seeds() {
    for target in TARGETS {
        let seeds = seeds(target.name);
        assert!(!seeds.is_empty(), "{} has no seeds", target.name);
        for (name, bytes) in seeds {
            eprintln!("{} {name}", target.name);
            (target.run)(&bytes);
        }
    }
}

#[test]
fn the_inputs_of_the_bugs_fuzzing_found_keep_the_property() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("regressions");
    let mut ran = 0;
    for entry in std::fs::read_dir(&dir).expect("regressions/").flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if !entry.path().is_dir() {
            continue;
        }
        let target = target(&name).unwrap_or_else(|| panic!("regressions/{name}: no such target"));
        for input in std::fs::read_dir(entry.path())
            .expect("a directory")
            .flatten()
        {
            eprintln!("{name} {}", input.file_name().to_string_lossy());
            (target.run)(&std::fs::read(input.path()).expect("a regression input"));
            ran += 1;
        }
    }
    assert!(ran > 0, "no regression inputs in {}", dir.display());
}

#[test]
fn an_own_data_input_splits_at_its_separator_line() {
    assert_eq!(
        split_own_data(b"a = 1\n%%\nx,y\n1,2\n"),
        (&b"a = 1"[..], &b"x,y\n1,2\n"[..])
    );
    assert_eq!(split_own_data(b"a = 1"), (&b"a = 1"[..], &b""[..]));
}

/// Broken JSON syntax in every JSON input is refused naming its line: each seed with a stray
/// `@` at the start of its second line (the targets check the property; this makes sure each
/// meets such an input, not only when fuzzing happens to).
#[test]
fn a_json_file_with_broken_syntax_is_refused_naming_the_line() {
    for name in [
        "problem-json",
        "task-list",
        "library",
        "model-config",
        "model-metrics",
        "session-state",
    ] {
        let target = target(name).unwrap();
        for (seed, bytes) in seeds(name) {
            let text = String::from_utf8(bytes).unwrap();
            let Some(at) = text.find('\n') else {
                // A one-line seed: break it on its first line.
                (target.run)(format!("@{text}").as_bytes());
                continue;
            };
            let broken = format!("{}\n@{}", &text[..at], &text[at + 1..]);
            assert!(
                serde_json::from_str::<Value>(&broken).is_err(),
                "{name} {seed}"
            );
            eprintln!("{name} {seed} broken at line 2");
            (target.run)(broken.as_bytes());
        }
    }
}

/// Broken TOML syntax in a scene or a part is refused naming its line: each seed with a stray
/// `=` line after its first line.
#[test]
fn a_toml_file_with_broken_syntax_is_refused_naming_the_line() {
    for name in ["scene-toml", "part-toml"] {
        let target = target(name).unwrap();
        for (seed, bytes) in seeds(name) {
            let text = String::from_utf8(bytes).unwrap();
            let at = text.find('\n').map_or(text.len(), |i| i + 1);
            let broken = format!("{}= 1\n{}", &text[..at], &text[at..]);
            assert!(broken.parse::<toml::Table>().is_err(), "{name} {seed}");
            (target.run)(broken.as_bytes());
        }
    }
}

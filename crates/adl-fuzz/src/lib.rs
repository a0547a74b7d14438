//! adl-fuzz: one fuzz target per input format adl reads, as plain functions of the input's
//! bytes.
//!
//! Each target writes the bytes where a user's file would be (a scratch directory), calls the
//! loader the commands call, and checks the property every input must have: the loader
//! returns, without a panic, either a value that holds its documented invariants (which the
//! target then uses as a command would: planning a problem, predicting with a model, driving a
//! session) or an error that is one line and names the file (and, when the input's JSON or
//! TOML syntax is broken, the line). Time and memory are bounded by
//! the runner: libFuzzer's `-timeout` per input, and in the fuzzing binary (`src/main.rs`) an
//! allocator that aborts on any single allocation over [`MAX_ALLOCATION`], so that a size read
//! from a file and trusted shows up as a crash.
//!
//! `cargo xtask fuzz TARGET --time S` builds `src/main.rs` with libFuzzer (only the workspace's
//! crates instrumented) and runs one target; the crate's tests run every target over its seeds
//! and over the inputs of the bugs fuzzing found (`regressions/<target>/<bug>`).

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use adl_commands::domains::{BlockInsertionEntry, LegoEntry, Registered};
use adl_commands::session::{SessionRequest, SessionSource};
use adl_eval::session::Session;
use adl_planner::{Order, Policy, Problem, SolverOptions};
use serde_json::Value;

/// The largest single allocation the fuzzing binary allows, bytes (64 MiB): far above what
/// any of the inputs a target takes (at most a few hundred KiB) needs.
pub const MAX_ALLOCATION: usize = 64 << 20;

/// One fuzz target.
pub struct Target {
    /// Its name (`cargo xtask fuzz NAME`).
    pub name: &'static str,
    /// What its input is.
    pub about: &'static str,
    /// Run one input; panics when the input breaks the property.
    pub run: fn(&[u8]),
}

/// Every target, in the order `cargo xtask fuzz --all` runs them.
pub const TARGETS: &[Target] = &[
    Target {
        name: "scene-toml",
        about: "a block-insertion scene file (scenes/*.toml), loaded into the domain",
        run: scene_toml,
    },
    Target {
        name: "part-toml",
        about: "a Lego part file (scenes/lego/*.toml), loaded into the domain",
        run: part_toml,
    },
    Target {
        name: "problem-json",
        about: "a problem file (scenes/example-problem.json), planned by every policy when small",
        run: problem_json,
    },
    Target {
        name: "task-list",
        about: "a task list of feature vectors (--tasks-file), planned with the committed model",
        run: task_list,
    },
    Target {
        name: "library",
        about: "a library file: skills of either domain (skills.json), or feature vectors",
        run: library,
    },
    Target {
        name: "own-data",
        about: "a schema (TOML, or JSON when it starts with {) and a CSV of pairs, split at a line `%%`",
        run: own_data,
    },
    Target {
        name: "model-config",
        about: "a model directory's config.json (beside the committed weights)",
        run: model_config,
    },
    Target {
        name: "model-weights",
        about: "a model directory's weights.bpk (beside the committed config)",
        run: model_weights,
    },
    Target {
        name: "model-metrics",
        about: "a model directory's metrics.json, as a session reads its skill spread",
        run: model_metrics,
    },
    Target {
        name: "session-lines",
        about: "the lines a robot controller sends a session of the example problem",
        run: session_lines,
    },
    Target {
        name: "session-state",
        about: "a session's --state file, resumed and driven to the end",
        run: session_state,
    },
];

/// The target named `name`.
pub fn target(name: &str) -> Option<&'static Target> {
    TARGETS.iter().find(|t| t.name == name)
}

/// The separator line between the schema and the CSV of an `own-data` input.
pub const OWN_DATA_SEPARATOR: &str = "\n%%\n";

/// The repository root (the committed examples and models the targets build on).
pub fn repository() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

thread_local! {
    static SCRATCH: RefCell<Option<PathBuf>> = const { RefCell::new(None) };
}

/// An empty scratch directory `name` of this thread: under `ADL_FUZZ_SCRATCH` when set (the
/// fuzzing binary's, one process; `cargo xtask fuzz` gives a relative path, the same on every
/// machine, so that the messages quoting it are too), else under the system's temporary
/// directory by process (tests run targets on several threads at once).
fn scratch(name: &str) -> PathBuf {
    let base = SCRATCH.with(|s| {
        s.borrow_mut()
            .get_or_insert_with(|| {
                let id = format!("{:?}", std::thread::current().id());
                let id: String = id.chars().filter(char::is_ascii_digit).collect();
                match std::env::var_os("ADL_FUZZ_SCRATCH") {
                    Some(root) => PathBuf::from(root).join(format!("thread-{id}")),
                    None => std::env::temp_dir()
                        .join("adl-fuzz")
                        .join(format!("{}-{id}", std::process::id())),
                }
            })
            .clone()
    });
    let dir = base.join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("cannot create the fuzz scratch directory");
    dir
}

fn write(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).expect("cannot write a fuzz input file");
}

/// The property of every rejection: one line that names `file`.
#[track_caller]
fn assert_one_line(error: &anyhow::Error, file: &Path) {
    let message = format!("{error:#}");
    assert!(!message.trim().is_empty(), "an empty error");
    assert!(
        !message.contains('\n') && !message.contains('\r'),
        "not one line: {message:?}"
    );
    let name = file.file_name().map(|n| n.to_string_lossy().into_owned());
    assert!(
        name.is_some_and(|n| message.contains(&n)),
        "the error does not name {}: {message:?}",
        file.display()
    );
}

/// The property of every rejection of a JSON file whose syntax is broken: it names the line,
/// `line N` with N at most the line of the first syntax error (a typed parser reads in order,
/// so it may stop earlier, at an unknown key say, never later).
#[track_caller]
fn assert_json_error_names_line(data: &[u8], error: &anyhow::Error) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Err(syntax) = serde_json::from_str::<Value>(text) else {
        return;
    };
    let message = format!("{error:#}");
    let named = message.match_indices("line ").any(|(at, key)| {
        let digits: String = message[at + key.len()..]
            .chars()
            .take_while(char::is_ascii_digit)
            .collect();
        digits
            .parse::<usize>()
            .is_ok_and(|l| (1..=syntax.line().max(1)).contains(&l))
    });
    assert!(
        named,
        "a JSON syntax error at line {} is refused without its line: {message:?}",
        syntax.line()
    );
}

/// The property of every rejection of a TOML file whose syntax is broken: it names the line
/// (`(line L)`, [`adl_text::parse_error`]'s) when the TOML parser points at one.
#[track_caller]
fn assert_toml_error_names_line(data: &[u8], error: &anyhow::Error) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Err(syntax) = text.parse::<toml::Table>() else {
        return;
    };
    if syntax.span().is_some() {
        let message = format!("{error:#}");
        assert!(
            message.contains("(line "),
            "a TOML syntax error is refused without its line: {message:?}"
        );
    }
}

/// A rejection of a JSON file: one line, names the file and, for broken syntax, the line.
#[track_caller]
fn assert_json_rejection(data: &[u8], error: &anyhow::Error, file: &Path) {
    assert_one_line(error, file);
    assert_json_error_names_line(data, error);
}

fn scene_toml(data: &[u8]) {
    let dir = scratch("scenes");
    let file = dir.join("fuzz.toml");
    write(&file, data);
    match BlockInsertionEntry.load(&dir) {
        Ok((domain, _)) => {
            let scene = &domain.scenes()[0];
            let b = scene.spec.board_size;
            assert!(b.is_finite() && b > 0.0, "board_size {b} accepted");
            for w in &scene.spec.walls {
                assert!(w.size.iter().chain(&w.center).all(|v| v.is_finite()));
            }
        }
        Err(e) => {
            assert_one_line(&e, &file);
            assert_toml_error_names_line(data, &e);
        }
    }
}

fn part_toml(data: &[u8]) {
    let dir = scratch("parts");
    let file = dir.join("fuzz.toml");
    write(&file, data);
    match LegoEntry.load(&dir) {
        Ok((domain, _)) => {
            let part = &domain.parts()[0];
            assert!((1..=adl_lego::MAX_PART_STUDS).contains(&part.cols));
            assert!((1..=adl_lego::MAX_PART_STUDS).contains(&part.rows));
        }
        Err(e) => {
            assert_one_line(&e, &file);
            assert_toml_error_names_line(data, &e);
        }
    }
}

/// Plan a small `problem` (at most 8 tasks) with every policy in both orders and check what
/// every plan must satisfy.
fn plan_small(problem: &Problem) {
    let n = problem.n();
    if n > 8 {
        return;
    }
    let options = SolverOptions {
        time_limit_s: Some(2.0),
        ..SolverOptions::default()
    };
    for order in [Order::Given, Order::Free] {
        let policies = Policy::all(n, order);
        let plans = adl_planner::plan_all(problem, &policies, &options)
            .unwrap_or_else(|e| panic!("a valid problem of {n} tasks did not plan: {e}"));
        let best = plans
            .iter()
            .filter(|p| p.policy.starts_with("exact"))
            .map(|p| p.expected_cost)
            .fold(f64::INFINITY, f64::min);
        for p in &plans {
            assert!(
                p.expected_cost.is_finite() && p.expected_cost >= 0.0,
                "{}: cost {}",
                p.policy,
                p.expected_cost
            );
            assert_eq!(p.decisions.len(), n, "{}", p.policy);
            if p.policy.starts_with("exact") {
                continue;
            }
            // No policy beats the exact optimum of its order (the given-order list also holds
            // in a free order: a free order can only be cheaper).
            let tolerance = 1e-6 * best.abs().max(1.0);
            if order == Order::Given {
                assert!(
                    p.expected_cost >= best - tolerance,
                    "{} {} beats the exact optimum {best}",
                    p.policy,
                    p.expected_cost
                );
            }
        }
    }
}

fn problem_json(data: &[u8]) {
    let dir = scratch("problem");
    let file = dir.join("problem.json");
    write(&file, data);
    let request = adl_commands::plan::PlanRequest {
        source: adl_commands::plan::PlanSource::Problem(file.clone()),
        domain: "block-insertion".into(),
        scenes: None,
        model: None,
        pretrained: None,
        library: None,
        save_library: None,
        seed: 0,
        costs: None,
        policy: "greedy".into(),
        order: Order::Given,
        time_limit: Some(2.0),
        gap: 0.0,
        max_assignments: 0,
        emit_problem: None,
        emit_tables: None,
    };
    match adl_commands::plan::plan(&request) {
        Ok(report) => plan_small(&report.problem),
        Err(e) => assert_json_rejection(data, &e, &file),
    }
}

/// The committed block-insertion model (loaded once).
fn committed_model() -> &'static adl_precond::Predictor {
    static MODEL: OnceLock<adl_precond::Predictor> = OnceLock::new();
    MODEL.get_or_init(|| {
        adl_data::model::load_model_unchecked(&repository().join("models/precond"))
            .expect("the committed model loads")
    })
}

fn task_list(data: &[u8]) {
    let dir = scratch("task-list");
    let file = dir.join("tasks.json");
    write(&file, data);
    let model = committed_model();
    let names = model.info().feature_names.clone();
    let parsed = adl_data::fsutil::read_json::<Value>(&file).and_then(|v| {
        adl_eval::features::parse_task_list(&v, &names, "tasks")
            .map(|list| (v, list))
            .map_err(|e| e.context(file.display().to_string()))
    });
    match parsed {
        Ok((value, list)) => {
            for t in &list.tasks {
                assert_eq!(t.features.len(), names.len());
                assert!(t.features.iter().all(|v| v.is_finite()), "{:?}", t.features);
            }
            if list.tasks.len() > 40 {
                return;
            }
            // The first third's features as the library, the whole list as the tasks: what
            // plan and session make of them.
            let library = Value::Array(
                list.tasks[..list.tasks.len() / 3]
                    .iter()
                    .map(|t| serde_json::json!(t.features))
                    .collect(),
            );
            match adl_eval::features::feature_tables(model, &value, Some(&library), None) {
                Ok(tables) => {
                    let problem = tables
                        .problem_of_all()
                        .expect("checked tables make a problem");
                    for i in 0..problem.n() {
                        assert!((0.0..=1.0).contains(&problem.rho_pre(i)));
                    }
                    plan_small(&problem);
                }
                Err(e) => {
                    // Only what the planner refuses of a parsed list (duplicate or reserved
                    // ids, costs out of range) or an empty one.
                    assert!(!e.message.contains('\n'), "{:?}", e.message);
                }
            }
        }
        Err(e) => assert_json_rejection(data, &e, &file),
    }
}

fn library(data: &[u8]) {
    let dir = scratch("library");
    let file = dir.join("library.json");
    write(&file, data);
    for result in [
        adl_eval::plan::read_library::<adl_sim::Skill>(&file).map(|l| l.len()),
        adl_eval::plan::read_library::<adl_lego::Skill>(&file).map(|l| l.len()),
        adl_data::fsutil::read_json::<Value>(&file).and_then(|v| {
            let names = committed_model().info().feature_names.clone();
            adl_eval::features::parse_task_list(&v, &names, "library")
                .map(|l| l.tasks.len())
                .map_err(|e| e.context(file.display().to_string()))
        }),
    ] {
        if let Err(e) = result {
            assert_json_rejection(data, &e, &file);
        }
    }
}

fn own_data(data: &[u8]) {
    let dir = scratch("own-data");
    let (schema, csv) = split_own_data(data);
    let schema_file = dir.join(if schema.first() == Some(&b'{') {
        "schema.json"
    } else {
        "schema.toml"
    });
    let csv_file = dir.join("pairs.csv");
    write(&schema_file, schema);
    write(&csv_file, csv);
    let schema = match adl_data::own_data::resolve_schema(&csv_file, None, None) {
        Ok((schema, _)) => schema,
        Err(e) => {
            assert_one_line(&e, &schema_file);
            if schema_file.extension().is_some_and(|x| x == "json") {
                assert_json_error_names_line(schema, &e);
            }
            return;
        }
    };
    match adl_data::own_data::read_pairs(&csv_file.display().to_string(), csv, &schema) {
        Ok(own) => {
            let set = &own.set;
            assert!(!set.samples.is_empty() && own.groups.len() >= 2);
            for (lo, hi) in &set.feature_ranges {
                assert!(lo.is_finite() && hi.is_finite() && lo < hi, "[{lo}, {hi}]");
            }
            for s in &set.samples {
                assert!((0.0..=1.0).contains(&s.target), "target {}", s.target);
                assert!(s.a.iter().chain(&s.b).all(|v| v.is_finite()));
            }
        }
        Err(e) => assert_one_line(&e, &csv_file),
    }
}

/// The schema and the CSV of an `own-data` input.
pub fn split_own_data(data: &[u8]) -> (&[u8], &[u8]) {
    let sep = OWN_DATA_SEPARATOR.as_bytes();
    match data.windows(sep.len()).position(|w| w == sep) {
        Some(at) => (&data[..at], &data[at + sep.len()..]),
        None => (data, &[]),
    }
}

/// A model directory in the scratch space: the committed block-insertion model's files with
/// `file` replaced by `bytes`.
fn model_dir_with(file: &str, bytes: &[u8]) -> PathBuf {
    let dir = scratch("model");
    let committed = repository().join("models/precond");
    for name in ["config.json", "weights.bpk", "metrics.json"] {
        if name == file {
            write(&dir.join(name), bytes);
        } else {
            std::fs::copy(committed.join(name), dir.join(name)).expect("cannot copy the model");
        }
    }
    dir
}

/// Load the model in `dir`; a loaded model predicts probabilities for inputs of its width.
fn load_and_predict(dir: &Path, file: &str, data: &[u8]) {
    match adl_data::model::load_model_unchecked(dir) {
        Ok(model) => {
            let k = model.features();
            let a: Vec<f64> = (0..k).map(|j| j as f64 * 0.01).collect();
            let b: Vec<f64> = (0..k).map(|j| 0.05 - j as f64 * 0.01).collect();
            match model.predict(&[(&a, &b), (&b, &a)]) {
                Ok(p) => assert!(p.iter().all(|p| (0.0..=1.0).contains(p)), "{p:?}"),
                // Weights that load and still predict NaN (huge ones overflowing f32).
                Err(e @ adl_precond::PrecondError::CorruptWeights(_)) => {
                    let message = e.to_string();
                    assert!(!message.contains('\n'), "not one line: {message:?}");
                }
                Err(e) => panic!("inputs of the model's width refused: {e}"),
            }
        }
        Err(e) => {
            assert_one_line(&e, &dir.join(file));
            if file.ends_with(".json") {
                assert_json_error_names_line(data, &e);
            }
        }
    }
}

fn model_config(data: &[u8]) {
    load_and_predict(&model_dir_with("config.json", data), "config.json", data);
}

fn model_weights(data: &[u8]) {
    load_and_predict(&model_dir_with("weights.bpk", data), "weights.bpk", data);
}

fn model_metrics(data: &[u8]) {
    let dir = model_dir_with("metrics.json", data);
    let file = dir.join("metrics.json");
    match adl_data::model::skill_offset_sd(&dir) {
        Ok(Some(sd)) => assert!(
            (0.0..=adl_data::model::MAX_SKILL_OFFSET_SD).contains(&sd),
            "skill_offset_sd {sd} accepted"
        ),
        Ok(None) => {}
        Err(e) => assert_json_rejection(data, &e, &file),
    }
}

/// A session request of the example problem (re-planning), kept in `state` when given.
fn example_request(state: Option<PathBuf>) -> SessionRequest {
    SessionRequest {
        source: SessionSource::Problem(repository().join("scenes/example-problem.json")),
        model: None,
        domain: "block-insertion".into(),
        costs: None,
        policy: "adl-replan".into(),
        update: true,
        time_limit: Some(2.0),
        gap: 0.0,
        state,
        record: None,
    }
}

/// Answer `line` (number `k`) and check the protocol: an answer is a JSON object; an error is
/// one line starting with the line number and changes nothing; the session survives a save
/// and a load unchanged.
fn answer_checked(session: &mut Session, line: &str, k: usize) {
    let before = session.clone();
    let (answer, changed) = adl_commands::session::answer(session, line, k, None);
    let object = answer.as_object().expect("an answer is a JSON object");
    if let Some(error) = object.get("error") {
        let message = error.as_str().expect("an error is a string");
        assert!(message.starts_with(&format!("line {k}: ")), "{message:?}");
        assert!(!message.contains('\n'), "not one line: {message:?}");
        assert!(!changed);
        assert_eq!(*session, before, "an error changed the session");
    }
    if !changed {
        assert_eq!(
            session.steps, before.steps,
            "the session changed unannounced"
        );
    }
    let saved = serde_json::to_string(&*session).expect("a session serializes");
    let loaded: Session = serde_json::from_str(&saved).expect("a saved session loads");
    assert_eq!(loaded, *session, "a saved session loads unchanged");
}

fn session_lines(data: &[u8]) {
    static FRESH: OnceLock<Session> = OnceLock::new();
    let mut session = FRESH
        .get_or_init(|| {
            adl_commands::session::open(&example_request(None)).expect("the example session")
        })
        .clone();
    let text = String::from_utf8_lossy(data);
    for (k, line) in text.lines().take(40).enumerate() {
        if !line.trim().is_empty() {
            answer_checked(&mut session, line, k + 1);
        }
    }
}

fn session_state(data: &[u8]) {
    let dir = scratch("session");
    let file = dir.join("state.json");
    write(&file, data);
    let mut session = match adl_commands::session::open(&example_request(Some(file.clone()))) {
        Ok(s) => s,
        Err(e) => return assert_json_rejection(data, &e, &file),
    };
    // Drive it to the end: every decision succeeds when acted on.
    let n = session.tables.n();
    for k in 1..=2 * n + 2 {
        let line = match &session.pending {
            None => r#"{"op":"next"}"#.to_string(),
            Some(p) => {
                let success = (p.action == adl_planner::Action::Act).then_some(true);
                serde_json::json!({"op": "observe", "task": p.task, "success": success}).to_string()
            }
        };
        answer_checked(&mut session, &line, k);
        if session.is_done() {
            break;
        }
    }
    answer_checked(&mut session, r#"{"op":"status"}"#, 2 * n + 3);
}

/// The seeds of target `name` (file name, bytes), made from the committed examples: the
/// scenes, parts, example problem, own-data example and models, and sessions of the example
/// problem driven from start to end.
pub fn seeds(name: &str) -> Vec<(String, Vec<u8>)> {
    let root = repository();
    let read = |p: &str| std::fs::read(root.join(p)).unwrap_or_else(|e| panic!("{p}: {e}"));
    let files = |dir: &str, ext: &str| -> Vec<(String, Vec<u8>)> {
        let mut paths: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
            .unwrap_or_else(|e| panic!("{dir}: {e}"))
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == ext))
            .collect();
        paths.sort();
        paths
            .into_iter()
            .map(|p| {
                let name = p
                    .file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned();
                (name, std::fs::read(&p).expect("a committed example"))
            })
            .collect()
    };
    let named = |name: &str, bytes: Vec<u8>| (name.to_string(), bytes);
    match name {
        "scene-toml" => files("scenes", "toml"),
        "part-toml" => files("scenes/lego", "toml"),
        "problem-json" => vec![named(
            "example-problem.json",
            read("scenes/example-problem.json"),
        )],
        "task-list" => vec![
            named("model-tasks.json", model_task_list().into_bytes()),
            named("own-data-tasks.json", read("scenes/own-data/tasks.json")),
        ],
        "library" => {
            let skills = |skill: Value| {
                serde_json::json!([{"train_task": "env1@0.0,0.0", "skill": skill}]).to_string()
            };
            let sim = serde_json::to_value(adl_sim::naive_skill()).expect("a skill serializes");
            let lego = serde_json::to_value(adl_lego::Skill {
                taps: vec![[0.5, 0.5], [0.2, 0.8]],
            })
            .expect("a skill serializes");
            vec![
                named("sim-skills.json", skills(sim).into_bytes()),
                named("lego-skills.json", skills(lego).into_bytes()),
                named("model-library.json", model_task_list().into_bytes()),
                named(
                    "own-data-library.json",
                    read("scenes/own-data/library.json"),
                ),
            ]
        }
        "own-data" => {
            let csv = String::from_utf8(read("scenes/own-data/pairs.csv")).expect("UTF-8");
            let head: String = csv.lines().take(40).map(|l| format!("{l}\n")).collect();
            let toml = String::from_utf8(read("scenes/own-data/schema.toml")).expect("UTF-8");
            let schema =
                adl_data::own_data::Schema::load(&root.join("scenes/own-data/schema.toml"))
                    .expect("the example schema");
            let json = serde_json::to_string(&schema).expect("a schema serializes");
            vec![
                named(
                    "toml",
                    format!("{toml}{OWN_DATA_SEPARATOR}{head}").into_bytes(),
                ),
                named(
                    "json",
                    format!("{json}{OWN_DATA_SEPARATOR}{head}").into_bytes(),
                ),
            ]
        }
        "model-config" => vec![
            named("precond.json", read("models/precond/config.json")),
            named("precond-lego.json", read("models/precond-lego/config.json")),
        ],
        "model-weights" => vec![
            named("precond.bpk", read("models/precond/weights.bpk")),
            named("precond-lego.bpk", read("models/precond-lego/weights.bpk")),
        ],
        "model-metrics" => vec![
            named("precond.json", read("models/precond/metrics.json")),
            named(
                "precond-lego.json",
                read("models/precond-lego/metrics.json"),
            ),
        ],
        "session-lines" => vec![
            named("readme-transcript", README_TRANSCRIPT.as_bytes().to_vec()),
            named("whole-session", example_sessions().1.into_bytes()),
        ],
        "session-state" => example_sessions()
            .0
            .into_iter()
            .enumerate()
            .map(|(k, s)| (format!("state-{k:02}.json"), s.into_bytes()))
            .collect(),
        _ => Vec::new(),
    }
}

/// The lines of the README's session transcript.
const README_TRANSCRIPT: &str = r#"{"op":"next"}
{"op":"observe","task":"peg-a1"}
{"op":"next"}
{"op":"observe","task":"peg-a2","success":false}
{"op":"status"}
{"op":"next"}
{"op":"observe","task":"lego-b1"}
{"op":"next"}
"#;

/// A task list of five feature-vector tasks for the committed model, in each of the forms a
/// list may take.
fn model_task_list() -> String {
    let names = committed_model().info().feature_names.clone();
    let by_name: serde_json::Map<String, Value> = names
        .iter()
        .enumerate()
        .map(|(j, n)| (n.clone(), Value::from(0.01 * (j + 1) as f64)))
        .collect();
    let vector = |x: f64| -> Vec<f64> { (0..names.len()).map(|j| x + 0.005 * j as f64).collect() };
    serde_json::json!({
        "costs": {"rob": 10, "hum": 100, "fail": 100, "demo": 200},
        "tasks": [
            {"id": "a", "features": by_name, "costs": {"hum": 80}},
            {"id": "b", "features": vector(0.02)},
            vector(0.05),
            vector(0.08),
            {"features": vector(0.03)}
        ]
    })
    .to_string()
}

/// The example problem's session driven to the end (every act succeeds): its state after
/// every line that changed it, and the lines.
fn example_sessions() -> (Vec<String>, String) {
    let mut session = adl_commands::session::open(&example_request(None)).expect("the example");
    let mut states = vec![serde_json::to_string_pretty(&session).expect("serializes")];
    let mut lines = String::new();
    for k in 1..=2 * session.tables.n() + 1 {
        let line = match &session.pending {
            None => r#"{"op":"next"}"#.to_string(),
            Some(p) => {
                let success = (p.action == adl_planner::Action::Act).then_some(k % 3 != 0);
                serde_json::json!({"op": "observe", "task": p.task, "success": success}).to_string()
            }
        };
        let (_, changed) = adl_commands::session::answer(&mut session, &line, k, None);
        if changed {
            states.push(serde_json::to_string_pretty(&session).expect("serializes"));
        }
        lines.push_str(&line);
        lines.push('\n');
    }
    (states, lines)
}

#[cfg(test)]
mod tests;

"""adl.train and adl.Predictor on the README's own-data example: training writes a model directory
with the schema, predictions are batched numpy arrays, and the plan of scenes/own-data/tasks.json
is the same from Python as from `cargo xtask plan --tasks-file` (decisions and costs)."""

import json
import shutil

import numpy as np
import pytest

import adl
from conftest import OWN, adl_cli, load_json


def test_train_writes_a_model_directory_that_records_the_schema(own_model):
    for f in ["config.json", "weights.bpk", "metrics.json", "schema.json", "calibration.csv"]:
        assert (own_model / f).is_file(), f
    schema = load_json(own_model / "schema.json")
    assert [f["name"] for f in schema["features"]] == ["peg_diameter_mm", "clearance_mm", "friction"]
    assert schema["outcome"] == {"successes": "successes", "trials": "trials"}
    metrics = load_json(own_model / "metrics.json")
    assert metrics["validation"]["mlp"]["roc_auc"] > 0.9
    assert metrics["domain"] == "peg-in-hole-example"
    p = adl.Predictor.load(own_model)
    assert p.schema == schema and p.domain == "peg-in-hole-example"
    assert p.feature_ranges[0] == (6.0, 30.0)


def test_the_same_seed_gives_the_same_model_from_python_and_the_cli(own_model, tmp_path):
    adl_cli("train", "--pairs", "scenes/own-data/pairs.csv", "--out", str(tmp_path / "cli"))
    for f in ["config.json", "weights.bpk", "schema.json"]:
        assert (tmp_path / "cli" / f).read_bytes() == (own_model / f).read_bytes(), f


def test_predict_takes_numpy_arrays_and_broadcasts_one_task(own_model):
    p = adl.Predictor.load(own_model)
    rng = np.random.default_rng(0)
    lo, hi = np.array(p.feature_ranges).T
    a = lo + (hi - lo) * rng.random((50, 3))
    b = lo + (hi - lo) * rng.random((50, 3))
    y = p.predict(a, b)
    assert y.shape == (50,) and y.dtype == np.float64 and ((0 <= y) & (y <= 1)).all()
    one = p.predict(a[0], b)
    assert one[7] == pytest.approx(p.predict(a[:1], b[7:8])[0])
    t = p.transfer_matrix(a[:4], b[:6])
    assert t.shape == (4, 6) and t[2, 5] == pytest.approx(p.predict(a[2], b[5])[0])
    with pytest.raises(adl.AdlError, match=r"shape \[50, 2\], expected \(n, 3\)"):
        p.predict(a[:, :2], b)
    with pytest.raises(adl.AdlError, match="train_features has 50 rows, test_features 49"):
        p.predict(a, b[:49])


def test_the_readme_example_plans_identically_from_python_and_the_cli(own_model):
    cli = json.loads(
        adl_cli("plan", "--tasks-file", "scenes/own-data/tasks.json", "--library",
                "scenes/own-data/library.json", "--model", str(own_model), "--policy", "all",
                "--json").stdout
    )
    p = adl.Predictor.load(own_model)
    tasks = load_json(OWN / "tasks.json")
    library = load_json(OWN / "library.json")
    problem = p.problem(tasks, library=library)
    py = adl.plan(problem, "all")
    assert [q.policy for q in py] == [c["policy"] for c in cli]
    for q, c in zip(py, cli):
        assert q.expected_cost == c["expected_cost"], q.policy
        assert q.to_dict()["decisions"] == c["decisions"], q.policy
    best = py[0]
    assert best.policy == "adl" and "learn" in best.actions
    assert any((d.skill or "").startswith("pretrained:lib") for d in best.decisions)
    # The problem the CLI emits is the one Python made.
    emitted = own_model.parent / "emitted.json"
    adl_cli("plan", "--tasks-file", "scenes/own-data/tasks.json", "--library",
            "scenes/own-data/library.json", "--model", str(own_model), "--emit-problem",
            str(emitted))
    assert load_json(emitted) == problem.to_dict()
    # Arrays in the model's feature order give the same tables.
    names = p.feature_names
    rows = [[t["features"][n] for n in names] if isinstance(t, dict) else t for t in tasks["tasks"]]
    lib = np.array([[t["features"][n] for n in names] for t in library["tasks"]])
    arrays = p.problem(np.array(rows), library=lib, costs=tasks["costs"])
    assert np.array_equal(arrays.transfer, problem.transfer)
    assert np.array_equal(arrays.rho_pre, problem.rho_pre)


def test_feature_vector_errors_are_the_command_lines_one_line_errors(own_model, tmp_path):
    p = adl.Predictor.load(own_model)
    cases = [
        ({"tasks": [[1, 2]]}, "tasks[0]: 2 values, the model takes 3"),
        ({"tasks": [{"features": {"friction": 0.2, "colour": 1}}]}, 'unknown feature "colour"'),
        ({"tasks": [{"features": {"friction": 0.2}}]}, 'missing feature "peg_diameter_mm"'),
    ]
    for doc, needle in cases:
        with pytest.raises(adl.AdlError) as e:
            p.problem(doc)
        assert needle in str(e.value) and "\n" not in str(e.value)
        path = tmp_path / "tasks.json"
        path.write_text(json.dumps(doc))
        cli = adl_cli("plan", "--tasks-file", str(path), "--model", str(own_model), check=False)
        assert cli.returncode != 0
        assert cli.stderr.strip() == f"error: {path}: {e.value}"
    with pytest.raises(adl.AdlError, match=r"tasks\[0\]: 4 values, the model takes 3"):
        p.problem(np.array([[1, 2, 3, 4]]))
    with pytest.raises(adl.AdlError, match=r"tasks\[1\]: 4 values, the model takes 3"):
        p.problem([[1, 2, 3], [1, 2, 3, 4]])


def test_bad_csvs_raise_one_line_errors_naming_the_line_and_column(tmp_path):
    text = (OWN / "pairs.csv").read_text().splitlines()
    header = text[0].split(",")
    col = header.index("train_friction")
    cells = text[3].split(",")
    cells[col] = "sticky"
    bad = tmp_path / "pairs.csv"
    bad.write_text("\n".join([text[0], text[1], text[2], ",".join(cells)] + text[4:]) + "\n")
    shutil.copy(OWN / "schema.toml", tmp_path / "schema.toml")
    with pytest.raises(adl.AdlError) as e:
        adl.train(bad, tmp_path / "m")
    assert str(e.value) == f'{bad}: line 4, column train_friction: "sticky" is not a number'
    cli = adl_cli("train", "--pairs", str(bad), "--out", str(tmp_path / "m"), check=False)
    assert cli.returncode != 0 and cli.stderr.strip() == f"error: {e.value}"
    with pytest.raises(adl.AdlError, match='no column "train_x"'):
        adl.train(OWN / "pairs.csv", tmp_path / "m", features=["x"])
    with pytest.raises(adl.AdlError, match="outside"):
        rates = tmp_path / "rates.csv"
        rates.write_text("train_task,train_a,test_a,success\ns1,0,0,1\ns2,1,0,1.5\n")
        adl.train(rates, tmp_path / "m", features=["a"])
    assert not (tmp_path / "m").exists()


def test_a_skill_aware_model_takes_the_skills_descriptions_and_a_tasks_model_refuses_them(own_model, root):
    p = adl.Predictor.load(root / "models" / "precond")
    names = p.skill_feature_names
    assert names == ["wall_push", "push_x_m", "push_z_m", "tilt_x_rad", "tilt_z_rad"]
    a = np.array([[0.1, 0.02, 0.1, 0.1], [0.1, 0.1, 0.1, 0.1]])
    b = np.array([[0.1, 0.03, 0.1, 0.1], [0.1, 0.1, 0.02, 0.1]])
    # A wall-push skill pushing along -x, and a tilt-only skill.
    d = np.array([[1.0, -0.032, 0.0, 0.0, 0.2], [0.0, 0.0, 0.0, 0.14, -0.14]])
    known = p.predict(a, b, d)
    assert known.shape == (2,) and ((0 <= known) & (known <= 1)).all()
    assert known[1] == pytest.approx(p.predict(a[1], b[1], d[1])[0])
    # Without descriptions the skills are not known: another prediction, as the CLI makes it.
    assert (p.predict(a, b) != known).any()
    with pytest.raises(adl.AdlError, match=r"skill_features: shape \[2, 4\], expected \(2, 5\)"):
        p.predict(a, b, d[:, :4])
    with pytest.raises(adl.AdlError, match=r"skill feature 1 \(push_x_m\) is NaN"):
        p.predict(a, b, np.array([1.0, np.nan, 0.0, 0.0, 0.0]))
    own = adl.Predictor.load(own_model)
    assert own.skill_feature_names == []
    with pytest.raises(adl.AdlError, match="the model takes none"):
        own.predict(np.ones(3) * 10, np.ones(3) * 10, np.zeros(2))


def test_predict_with_spread_gives_each_predictions_spread_and_a_model_without_one_says_so(root, tmp_path):
    import json
    import shutil

    p = adl.Predictor.load(root / "models" / "precond")
    assert p.ensemble == 5
    spread = p.spread
    assert set(spread) >= {"scale", "floor", "skills"}
    a = np.array([[0.1, 0.02, 0.1, 0.1], [0.1, 0.1, 0.1, 0.1]])
    b = np.array([[0.1, 0.03, 0.1, 0.1], [0.1, 0.1, 0.02, 0.1]])
    mean, sd = p.predict(a, b, spread=True)
    assert (mean == p.predict(a, b)).all()
    assert sd.shape == (2,) and np.isfinite(sd).all() and (sd >= spread["floor"]).all()
    old = tmp_path / "old"
    shutil.copytree(root / "models" / "precond", old)
    config = json.loads((old / "config.json").read_text())
    del config["spread"]
    (old / "config.json").write_text(json.dumps(config))
    without = adl.Predictor.load(old)
    assert without.spread is None
    assert (without.predict(a, b) == mean).all()
    with pytest.raises(adl.AdlError, match="the model has no fitted spread"):
        without.predict(a, b, spread=True)


def test_patch_adapts_a_model_to_a_world_with_fewer_successes(own_model, tmp_path):
    """adl.patch on the example's pairs with a third of the successes: the fitted shift is
    negative, the patched predictions lower, the cross-validated log loss better, and the
    CLI writes the same patch; a bad CSV is one AdlError and writes nothing."""
    lines = (OWN / "pairs.csv").read_text().splitlines()
    header = lines[0].split(",")
    k = header.index("successes")
    rows = []
    for line in lines[1:]:
        cells = line.split(",")
        cells[k] = str(int(cells[k]) // 3)
        rows.append(",".join(cells))
    worse = tmp_path / "outcomes.csv"
    worse.write_text("\n".join([lines[0], *rows]) + "\n")
    report = adl.patch(own_model, worse, tmp_path / "patched")
    assert report["form"] == "shift" and report["fitted"]["slope"] == 1.0
    assert report["fitted"]["shift"] < 0
    assert report["observed_rate"] < report["predicted_before"]
    assert abs(report["predicted_after"] - report["observed_rate"]) < abs(
        report["predicted_before"] - report["observed_rate"]
    )
    assert report["cv_log_loss_after"] < report["cv_log_loss_before"]
    base, patched = adl.Predictor.load(own_model), adl.Predictor.load(tmp_path / "patched")
    a = np.array([[12.0, 1.0, 0.5], [20.0, 0.5, 0.3]])
    assert np.all(patched.predict(a, a) < base.predict(a, a))
    adl_cli("train", "--base", str(own_model), "--pairs", str(worse), "--out", str(tmp_path / "cli"))
    assert (tmp_path / "cli" / "config.json").read_bytes() == (
        tmp_path / "patched" / "config.json"
    ).read_bytes()
    affine = adl.patch(own_model, worse, tmp_path / "affine", form="affine")
    assert affine["form"] == "affine" and affine["fitted"]["slope"] != 1.0
    with pytest.raises(adl.AdlError, match='form "slope"'):
        adl.patch(own_model, worse, tmp_path / "m", form="slope")
    bad = tmp_path / "bad.csv"
    bad.write_text("train_task,success\ns1,1\n")
    with pytest.raises(adl.AdlError, match="train_peg_diameter_mm"):
        adl.patch(own_model, bad, tmp_path / "m")
    assert not (tmp_path / "m").exists()

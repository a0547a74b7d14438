"""The Python example of the package's README (crates/adl-py/README.md), run as written (in a scratch directory that sees the repository's
scenes/ and models/, so that its out/own-model does not touch the work tree)."""

import contextlib
import io
import os
import re

from conftest import ROOT


def test_the_readme_python_example_runs_and_prints_the_cli_plans_cost(tmp_path):
    readme = (ROOT / "crates" / "adl-py" / "README.md").read_text()
    section = readme[readme.index("## Python\n"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    for name in ["scenes", "models"]:
        (tmp_path / name).symlink_to(ROOT / name)
    cwd = os.getcwd()
    out = io.StringIO()
    try:
        os.chdir(tmp_path)
        with contextlib.redirect_stdout(out):
            exec(compile(code, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("0.98"), lines[0]
    assert lines[1].startswith("647.3"), lines[1]
    assert (tmp_path / "out" / "own-model" / "schema.json").is_file()

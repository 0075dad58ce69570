"""The README's Python examples run as written (in a scratch folder: they write my-run/ and
my-sweep/ where they run) and write the folders they say they write."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks():
    return re.findall(r"```python\n(.*?)```", README.read_text(), re.S)


def test_the_readme_shows_the_public_api():
    code = "\n".join(_python_blocks())
    for call in ("ski_ocp.load(", "ski_ocp.solve(", "result.solution.sample(", "result.save(",
                 "ski_ocp.sweep(", "ski_ocp.open_result(", "result.figures(", "overrides="):
        assert call in code, call


@pytest.mark.slow      # an optimal flight at the default mesh, its figures, a 2-point sweep
def test_the_readme_python_examples_run_as_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocks = _python_blocks()
    assert blocks
    for k, block in enumerate(blocks):
        exec(compile(block, f"README.md, Python block {k + 1}", "exec"), {})
    assert (tmp_path / "my-run" / "solution.json").is_file()
    assert (tmp_path / "my-run" / "trajectory.png").is_file()
    assert (tmp_path / "my-sweep" / "summary.csv").is_file()

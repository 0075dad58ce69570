"""Documentation the package points to exists: every ``docs/NAME.md`` named in a docstring or
comment of ski_ocp, and the public API's docstrings, which state what each parameter is."""

import inspect
import re
from pathlib import Path

import ski_ocp

ROOT = Path(__file__).resolve().parents[1]


def test_every_docs_file_the_package_names_exists():
    named = set()
    for path in (ROOT / "ski_ocp").rglob("*.py"):
        named |= set(re.findall(r"docs/([A-Z_]+\.md)", path.read_text()))
    assert named, "the package points to no docs/ file"
    assert sorted(n for n in named if not (ROOT / "docs" / n).is_file()) == []


def test_public_functions_document_every_parameter():
    for fn in (ski_ocp.load, ski_ocp.solve, ski_ocp.sweep, ski_ocp.open_result):
        doc = inspect.getdoc(fn)
        for name in inspect.signature(fn).parameters:
            assert re.search(rf"^{name} :", doc, re.M), (fn.__name__, name)

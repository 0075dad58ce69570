"""What the bundled Ipopt accepts: its linear solvers (probed) and its options (a shipped table).

A problem's ``solver.linear_solver`` and ``solver.options`` are checked here while the problem is
validated, so that a solver this CasADi build cannot load, an unknown option or a value of the
wrong type is a one-line input error before any solve (see ``docs/PROBLEMS.md``).

``ipopt_options.json`` is generated from the bundled Ipopt's own documentation::

    python -m ski_ocp.problems.ipopt    # rewrites ski_ocp/problems/ipopt_options.json
"""

from __future__ import annotations

import difflib
import json
import math
import re
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

TABLE = Path(__file__).resolve().parent / "ipopt_options.json"

# Ipopt's own list of linear solvers; which of them load depends on the build and on HSL
DEFAULT_LINEAR_SOLVER = "mumps"   # bundled with CasADi's Ipopt: always loads
LINEAR_SOLVERS = ("mumps", "ma27", "ma57", "ma77", "ma86", "ma97", "spral", "pardiso",
                  "pardisomkl")

# Each candidate is solved in a child process of its own: an HSL or Pardiso loader that fails
# prints on the C stdout and, in some builds, crashes the process (SIGSEGV for pardisomkl here).
_PROBE = """
import sys
import casadi as ca
x = ca.SX.sym("x")
s = ca.nlpsol("probe", "ipopt", {"x": x, "f": (x - 1) ** 2},
              {"ipopt.linear_solver": sys.argv[1], "ipopt.print_level": 0, "ipopt.sb": "yes",
               "print_time": 0, "error_on_fail": False})
s(x0=0)
sys.exit(0 if s.stats()["success"] else 3)
"""


def _probe(names) -> dict:
    """``{name: True/False/None}``: solved, failed, or the child could not run."""
    try:
        children = {name: subprocess.Popen([sys.executable, "-c", _PROBE, name],
                                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                    for name in names}
    except OSError:
        return {name: None for name in names}
    found = {}
    try:
        for name, child in children.items():
            try:
                found[name] = child.wait(timeout=120) == 0
            except subprocess.TimeoutExpired:
                found[name] = None
    finally:   # on a timeout or Ctrl-C no probe outlives the caller
        for child in children.values():
            if child.poll() is None:
                child.kill()
                child.wait()
    return found


@lru_cache(maxsize=None)
def _loads(name: str) -> bool | None:
    return _probe([name])[name]


@lru_cache(maxsize=1)
def available_linear_solvers() -> tuple[str, ...]:
    """Linear solvers this CasADi/Ipopt build can load, probed once per process (about a
    second: one child process per candidate, in parallel).

    Returns
    -------
    tuple of str
        The names of :data:`LINEAR_SOLVERS` that solved a one-variable NLP.
    """
    return tuple(name for name, ok in _probe(LINEAR_SOLVERS).items() if ok)


def check_linear_solver(value: str) -> str:
    """Pydantic validator: ``value`` must be a linear solver this build can load (a probe that
    cannot run at all refuses nothing). MUMPS, the one CasADi's Ipopt is built with and the
    default, is not probed; any other name is probed at most once per process."""
    if value == DEFAULT_LINEAR_SOLVER:
        return value
    if _loads(value) is False:
        raise ValueError(f"linear solver '{value}' cannot be loaded by this CasADi/Ipopt build;"
                         f" available: {', '.join(available_linear_solvers()) or 'none'}")
    return value


@lru_cache(maxsize=1)
def option_table() -> dict:
    """Ipopt's options by name: ``{"type": real|integer|string, "lower", "upper",
    "lower_strict", "upper_strict", "values"}`` (``values`` None: any string)."""
    return json.loads(TABLE.read_text(encoding="utf-8"))


def _check_value(name: str, value, spec: dict) -> None:
    kind = spec["type"]
    if kind == "string":
        if not isinstance(value, str):
            raise ValueError(f"option '{name}' takes a string, got {value!r:.40}")
        if spec["values"] is not None and value not in spec["values"]:
            raise ValueError(f"option '{name}' must be one of {', '.join(spec['values'])}"
                             f" (got {value!r:.40})")
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        wanted = "an integer" if kind == "integer" else "a number"
        raise ValueError(f"option '{name}' takes {wanted}, got {value!r:.40}")
    if kind == "integer" and not isinstance(value, int):
        raise ValueError(f"option '{name}' takes an integer, got {value!r:.40}")
    if kind == "integer" and abs(value) >= 2 ** 31:
        raise ValueError(f"option '{name}' is out of the integer range (got {value:.3g})")
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"option '{name}' must be finite, got {value}")
    lo, hi = spec.get("lower"), spec.get("upper")
    if lo is not None and (value < lo or (spec.get("lower_strict") and value == lo)):
        raise ValueError(f"option '{name}' must be {'>' if spec.get('lower_strict') else '>='} "
                         f"{lo:g}, got {value:g}")
    if hi is not None and (value > hi or (spec.get("upper_strict") and value == hi)):
        raise ValueError(f"option '{name}' must be {'<' if spec.get('upper_strict') else '<='} "
                         f"{hi:g}, got {value:g}")


def check_ipopt_options(options: dict) -> dict:
    """Pydantic validator: every entry of ``solver.options`` is an Ipopt option of its type and
    range (names and types from the bundled Ipopt's documentation)."""
    table = option_table()
    for name, value in options.items():
        if name not in table:
            close = difflib.get_close_matches(str(name), table, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise ValueError(f"unknown Ipopt option '{name:.40}'{hint}")
        _check_value(name, value, table[name])
        if name == "linear_solver":
            check_linear_solver(value)
    return options


# --------------------------------------------------------------------------- the table
_BOUND = r"(-?[0-9.eE+-]+|[+-]?inf)"


def _parse_range(text: str, name: str) -> dict:
    """``0 < tol``, ``0 &le; print_level &le; 12``, ``-inf < x < +inf`` → bounds."""
    text = text.replace("&le;", "<=")
    out = {"lower": None, "upper": None, "lower_strict": False, "upper_strict": False}
    m = re.search(_BOUND + r"\s*(<=|<)\s*" + re.escape(name) + r"\b", text)
    if m and "inf" not in m.group(1):
        out["lower"], out["lower_strict"] = float(m.group(1)), m.group(2) == "<"
    m = re.search(r"\b" + re.escape(name) + r"\s*(<=|<)\s*" + _BOUND, text)
    if m and "inf" not in m.group(2):
        out["upper"], out["upper_strict"] = float(m.group(2)), m.group(1) == "<"
    return out


def parse_documentation(text: str) -> dict:
    """Ipopt's ``print_options_mode doxygen`` documentation → the option table."""
    table = {}
    for block in text.split("\\anchor OPT_")[1:]:
        name = block.split(None, 1)[0]
        m = re.search(r"this (real|integer|string) option", block)
        if not m:
            continue
        spec = {"type": m.group(1)}
        if spec["type"] == "string":
            values = re.findall(r"^ - ([^:\s]+):", block, flags=re.M)
            spec["values"] = None if (not values or "*" in values) else values
        else:
            rng = re.search(r"valid range for this \w+ option is (.*?) and its default", block,
                            flags=re.S)
            spec.update(_parse_range(rng.group(1) if rng else "", name))
        table[name] = spec
    # accepted by Ipopt but missing from its printed documentation
    table.setdefault("sb", {"type": "string", "values": ["yes", "no"]})
    return table


def _documentation() -> str:
    """Run the bundled Ipopt once with ``print_options_documentation`` (in a child process:
    Ipopt prints on the C stdout)."""
    code = ("import casadi as ca\nx = ca.SX.sym('x')\n"
            "s = ca.nlpsol('s', 'ipopt', {'x': x, 'f': x**2}, {'print_time': 0,"
            " 'ipopt.print_options_documentation': 'yes', 'ipopt.print_options_mode': 'doxygen',"
            " 'ipopt.print_advanced_options': 'yes', 'ipopt.sb': 'yes'})\ns(x0=1)\n")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout


def main() -> int:
    table = parse_documentation(_documentation())
    TABLE.write_text(json.dumps(table, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"{len(table)} Ipopt options written to {TABLE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

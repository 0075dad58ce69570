"""``ski-ocp list``, ``show``, ``validate``, ``schema``: the commands on problem files, which
solve nothing (``list`` reads YAML only; none of them loads matplotlib or scipy)."""

from __future__ import annotations

import json
import sys

from ski_ocp import problems
from ski_ocp.app.cli_help import EXIT_INPUT, EXIT_OK, say
from ski_ocp.app.run import check
from ski_ocp.app.show import resolved_yaml
from ski_ocp.errors import InputError


def cmd_list(args) -> int:
    rows = []
    for name, path in problems.named_problems().items():
        try:
            data, _, _ = problems.load_raw(path)
            desc = data.get("description", "")
        except InputError as err:
            desc = f"(invalid: {err})"
        rows.append((name, desc))
    if args.json:
        print(json.dumps([{"name": n, "description": d} for n, d in rows]))
        return EXIT_OK
    width = max(len(n) for n, _ in rows)
    for n, d in rows:
        print(f"{n:<{width}}  {d}")
    return EXIT_OK


def cmd_show(args) -> int:
    problem, _ = problems.load(args.problem, args.set)
    print(resolved_yaml(problem), end="")
    return EXIT_OK


def cmd_validate(args) -> int:
    bad = 0
    for f in args.files:
        try:
            problem, _ = problems.load(f)
            try:
                check(problem)
            except InputError as err:
                if err.file is not None:
                    raise
                raise InputError(err.message, file=f, field=err.field) from None
            say(args, f"{f}: ok")
        except InputError as err:
            bad += 1
            print(str(err), file=sys.stderr)
    return EXIT_INPUT if bad else EXIT_OK


def cmd_schema(args) -> int:
    schema = problems.problem_schema() if args.resolved else problems.problem_file_schema()
    print(json.dumps(schema, indent=2))
    return EXIT_OK

"""Problem files: YAML → merged data (``extends:``, ``--set`` overrides, ``files.py``) →
validated problem (the pydantic schema, ``schema.py``).

Every mistake becomes one :class:`~ski_ocp.errors.InputError` line naming the file, the line
(when the YAML parser knows it), the field path and what is wrong.
"""

from __future__ import annotations

import copy
from pathlib import Path

from pydantic import ValidationError

from ski_ocp.errors import InputError
from ski_ocp.problems.files import (
    PROBLEMS_DIR,
    apply_overrides,
    load_raw,
    locate,
    located,
    named_problems,
    parse_assignment,
)
from ski_ocp.problems.registered import data_files, models, problem_class

__all__ = ["PROBLEMS_DIR", "apply_overrides", "load_raw", "locate", "named_problems",
           "parse_assignment", "validate", "load", "check_files", "located", "read", "resolved",
           "refuse_unused", "override", "given_fields"]


def validate(data: dict, *, file=None, lines=None):
    """Validate merged problem data; raise one InputError for the first problem found."""
    lines = lines or {}
    model = data.get("model")
    cls = problem_class(model)
    if cls is None:
        known = models()
        if not known:
            raise InputError("no sport is registered to read it: load problems with "
                             "ski_ocp.load (or import ski_ocp.app.sports first)", file=file,
                             field="model", line=lines.get(("model",)))
        raise InputError("must be " + " or ".join(repr(m) for m in known) if model is not None
                         else f"missing ({' or '.join(known)})", file=file, field="model",
                         line=lines.get(("model",)))
    try:
        return cls.model_validate(data)
    except ValidationError as err:
        first = _first_error(err.errors())
        loc = tuple(str(p) for p in first["loc"])
        field = ".".join(loc) or None
        line = None
        for n in range(len(loc), 0, -1):
            if lines.get(loc[:n]):
                line = lines[loc[:n]]
                break
        msg = first["msg"]
        if first["type"] == "missing" and loc and loc[-1].isdigit():
            loc = loc[:-1]
            field = ".".join(loc)
            msg = f"too few values (item {int(first['loc'][-1]) + 1} is missing)"
        elif first["type"] == "extra_forbidden":
            msg = "unknown field"
        elif first["type"] == "missing":
            msg = "required field missing"
        elif "input" in first and first["type"] not in ("value_error",):
            shown = repr(first["input"])
            if len(shown) > 40:
                shown = shown[:37] + "..."
            msg = f"{msg} (got {shown})"
        msg = msg.replace("Value error, ", "")
        raise InputError(msg, file=file, field=field, line=line) from None


def _first_error(errors: list) -> dict:
    """The first of pydantic's errors, with the alternatives of a union field (``auto`` or a
    number, say: one error per alternative, each under its own tag such as
    ``literal['auto']``) read as one: the field without the tag, and for a number the
    number's own complaint (``greater than or equal to 0``), for anything else every
    alternative (``'auto' or a valid number``)."""
    first = errors[0]
    loc = tuple(first["loc"])
    if not loc:
        return first
    group = [e for e in errors if tuple(e["loc"])[:-1] == loc[:-1] and len(e["loc"]) == len(loc)]
    tags = [str(e["loc"][-1]) for e in group]
    if len(group) < 2 or not any(not t.isidentifier() and not t.isdigit() for t in tags):
        return first
    value = first.get("input")
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    choice = next((e for e in group if number and e["type"] != "literal_error"), None)
    if choice is None:
        wants = [e["msg"].removeprefix("Input should be ") for e in group]
        choice = {**first, "msg": "Input should be " + " or ".join(dict.fromkeys(wants))}
    return {**choice, "loc": loc[:-1]}


def resolved(data: dict, lines: dict, path) -> dict:
    """A problem's merged data with every default filled in: validated (errors name ``path``
    and its lines), its given fields checked against what its task reads
    (:func:`refuse_unused`), and dumped as ``ski-ocp show`` prints it. A file that ``extends:``
    this problem, and ``--set``, override fields of these values."""
    problem = validate(copy.deepcopy(data), file=path, lines=lines)
    refuse_unused(problem, {loc: (path, line) for loc, line in lines.items()})
    return problem.model_dump(mode="json")


def read(name_or_file, overrides: list[str] | None = None, origins: dict | None = None):
    """A problem file, its ``extends:`` chain and the overrides, merged but not validated:
    (data, lines of the file itself, its path, applied overrides).

    Each parent is resolved before its child's fields merge into it, and the overrides go
    into the file's resolved values, so that one field of a section the file (or its parent)
    does not spell out can be changed alone (``controls.knee_torque.ub``: the lower bound
    stays the resolved one). A file that is not valid without its overrides takes them as
    read, and its errors come from the validation after them."""
    data, lines, path = load_raw(name_or_file, origins=origins, resolve=resolved)
    if overrides:
        try:
            data = {**resolved(data, lines, path), "name": data["name"]}
        except InputError:
            pass
    try:
        applied = apply_overrides(data, overrides)
    except InputError as err:
        raise InputError(err.message, file=path, field=err.field) from None
    return data, lines, path, applied


def given_fields(lines: dict, path, applied) -> dict:
    """Field path (a tuple) → (file, line) of what a file and its overrides give themselves
    (``--set`` fields as ("--set", None)), for :func:`refuse_unused`."""
    given = {loc: (path, line) for loc, line in lines.items()}
    given.update({tuple(p.split(".")): ("--set", None) for p, _ in applied})
    return given


def refuse_unused(problem, given: dict, changed: bool = False) -> None:
    """Refuse a field that a file or an override gives but the problem's task does not read
    (``inrun`` on a flight, ``cycle`` on a push, ``controls.knee_torque`` on the four-link
    jumper): each sport's problem declares them (``unused_fields``). ``given`` maps a field
    path (a tuple) to (file, line), or ("--set", None) for an override (``--vary``: a
    sweep's axis). A field given at its default value changes nothing and passes (a problem
    printed by ``ski-ocp show`` loads back), unless ``changed`` (a sweep's axes vary it)."""
    unused = problem.unused_fields() if hasattr(problem, "unused_fields") else {}
    if not unused:
        return
    for loc, (file, line) in given.items():
        for n in range(1, len(loc) + 1):
            why = unused.get(".".join(loc[:n]))
            if why is None or not changed and _at(problem, loc[:n]) == _at(
                    _defaults(type(problem)), loc[:n]):
                continue    # a field at its default (what ``show`` prints) changes nothing
            field = ".".join(loc)
            if file in ("--set", "--vary"):
                raise InputError(f"not used by this problem: {why} (from {file} {field})",
                                 field=field)
            raise InputError(f"not used by this problem: {why}; remove it", file=file,
                             field=field, line=line)


def _defaults(cls):
    """The problem class's defaults, as a nested dict (required fields left out)."""
    out = {}
    for name, info in cls.model_fields.items():
        if not info.is_required():
            value = info.get_default(call_default_factory=True)
            out[name] = value.model_dump(mode="json") if hasattr(value, "model_dump") else value
    return out


def _at(data, loc: tuple):
    """The value at a field path of a problem or a nested dict (JSON form), None if absent."""
    node = data.model_dump(mode="json") if hasattr(data, "model_dump") else data
    for part in loc:
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def override(problem, assignments: list[str]):
    """A validated problem with ``path=value`` assignments applied to its resolved values
    (the Python API's ``load(problem, overrides=...)``)."""
    data = problem.model_dump(mode="json")
    applied = apply_overrides(data, assignments)
    out = validate(data)
    refuse_unused(out, {tuple(p.split(".")): ("--set", None) for p, _ in applied})
    return out


def load(name_or_file, overrides: list[str] | None = None):
    """Load, merge, override and validate a problem. Returns (problem, applied overrides)."""
    origins: dict = {}
    data, lines, path, applied = read(name_or_file, overrides, origins)
    try:
        problem = validate(data, file=path, lines=lines)
    except InputError as err:
        hit = next((p for p, _ in applied if err.field and (err.field == p or err.field.startswith(
            p + ".") or p.startswith(err.field + "."))), None)
        if hit is None:
            raise
        # the bad value came from the command line, not from the file's line
        raise InputError(f"{err.message} (from --set {hit})", file=path, field=err.field) \
            from None
    try:
        refuse_unused(problem, given_fields(lines, path, applied))
    except InputError as err:
        raise InputError(err.message, file=err.file or path, field=err.field,
                         line=err.line) from None
    check_files(problem, path, lines)
    origins.update({tuple(p.split(".")): ("--set", None) for p, _ in applied})
    problem._origins = {"file": path, "fields": origins}
    return problem, applied


def check_files(problem, path, lines):
    """Every data file the problem refers to exists (its sport names them:
    :func:`ski_ocp.problems.schema.data_files`)."""
    for loc, ref in data_files(problem):
        if ref and not Path(ref).exists():
            raise InputError(f"file not found: {ref}", file=path, field=".".join(loc),
                             line=lines.get(loc))

"""The values of a swept field: ``'start:stop:step'``, ``'v1,v2,...'``, a number or a list of
numbers, read the same from a ``--vary`` flag and from a problem's ``sweep:`` block (where the
schema reads them at validation, so that ``ski-ocp validate`` refuses what a sweep would)."""

from __future__ import annotations

import math

from ski_ocp.errors import InputError


def parse_values(spec, path: str, unique: bool = True,
                 field: str | None = None) -> tuple[float, ...]:
    """``'start:stop:step'`` (inclusive of stop when the steps land on it within 1e-9 of a
    step), ``'v1,v2,...'``, a single number, or a list of numbers (repeats allowed only when
    not ``unique``: fields varied together). Errors name ``field`` (default ``--vary PATH``)."""
    def bad(msg):
        return InputError(msg, field=f"--vary {path}" if field is None else field)
    if isinstance(spec, (list, tuple)):
        items = list(spec)
    elif isinstance(spec, (int, float)) and not isinstance(spec, bool):
        items = [spec]
    elif isinstance(spec, str):
        text = spec.strip()
        if not text:
            raise bad("no values given")
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise bad(f"a range is start:stop:step, got '{text}'")
            try:
                start, stop, step = (float(x) for x in parts)
            except ValueError:
                raise bad(f"range bounds must be numbers, got '{text}'") from None
            if not all(map(math.isfinite, (start, stop, step))):
                raise bad(f"range bounds must be finite, got '{text}'")
            if step == 0 or (stop - start) * step < 0:
                raise bad(f"step {step:g} does not lead from {start:g} to {stop:g}")
            span = (stop - start) / step   # inf for 0:1e308:1e-300
            if not span <= 100000:
                raise bad(f"range '{text}' has more than 100000 points")
            n = int(math.floor(span + 1e-9))
            if n > 100000:
                raise bad(f"range '{text}' has more than 100000 points")
            # k*step from start (not repeated addition): no drift; rounding to 12 digits makes
            # 22 + 3*0.1 the same point as the literal 22.3
            return tuple(float(f"{start + k * step:.12g}") for k in range(n + 1))
        items = [x for x in text.split(",")]
    else:
        raise bad(f"cannot read values {spec!r}")
    out = []
    for x in items:
        try:
            if isinstance(x, bool):
                raise ValueError
            v = float(x.strip() if isinstance(x, str) else x)
        except (TypeError, ValueError):
            raise bad(f"not a number: '{x}'") from None
        if not math.isfinite(v):
            raise bad(f"not a finite number: '{x}'")
        out.append(float(f"{v:.12g}"))
    if not out:
        raise bad("no values given")
    if unique and len(set(out)) != len(out):
        raise bad("repeated values")
    return tuple(out)

"""Motion-capture input: the markers of a C3D file, the format motion-capture systems write,
and the sagittal-plane film the jumper model reads from them (see
``docs/MEASURED_FLIGHTS.md``).

The file is read by ``ezc3d`` (pyomeca; ``pip install ski-ocp[c3d]``) in a child process:
``ezc3d`` is a C++ library, and on damaged files it was measured to crash the process
(segmentation fault) or not to return, so the child runs under a time and memory limit and
only arrays come back. Before that, the header is checked here (signature, processor type,
counts against the file's size), which turns the common damage (not a C3D file, truncation)
into a precise message.

Markers (defaults: the labels ``ski_tail, ski_tip, ankle, hip, shoulder, wrist``) give the link
angles from the pairs tail→tip (th1), ankle→hip (th2), hip→shoulder (th3), shoulder→wrist
(th4) and x, y from the ski tail; for the five-link jumper (with knees) a ``knee`` marker too,
and the pairs ankle→knee (th2), knee→hip (th3), hip→shoulder (th4), shoulder→wrist (th5); in
the plane of two lab axes (default X forward, Z up).
Positions are converted from ``POINT:UNITS`` to m. A frame where a needed marker is missing
(NaN, a negative residual, or all three coordinates exactly zero, the old C3D convention) is
dropped and counted.
"""

from __future__ import annotations

import math
import signal
import struct
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ski_ocp.errors import InputError

MARKER_ROLES = ("ski_tail", "ski_tip", "ankle", "hip", "shoulder", "wrist")
LINK_MARKERS = {"th1": ("ski_tail", "ski_tip"), "th2": ("ankle", "hip"),
                "th3": ("hip", "shoulder"), "th4": ("shoulder", "wrist")}
#: The five-link jumper's (with knees): the knee marker splits the legs into shanks and thighs.
KNEE_MARKER_ROLES = ("ski_tail", "ski_tip", "ankle", "knee", "hip", "shoulder", "wrist")
KNEE_LINK_MARKERS = {"th1": ("ski_tail", "ski_tip"), "th2": ("ankle", "knee"),
                     "th3": ("knee", "hip"), "th4": ("hip", "shoulder"),
                     "th5": ("shoulder", "wrist")}
UNITS_TO_M = {"mm": 1e-3, "cm": 1e-2, "dm": 0.1, "m": 1.0}
MAX_C3D_BYTES = 200_000_000
READ_TIMEOUT_S = 60.0
READ_MEMORY_BYTES = 4_000_000_000
_PROCESSORS = {84: "Intel", 85: "DEC", 86: "MIPS"}
INSTALL_HINT = "reading C3D files needs ezc3d: pip install 'ski-ocp[c3d]' (or pip install ezc3d)"


@dataclass
class C3DMarkers:
    """Marker trajectories of a C3D file: ``labels``, ``rate`` [Hz], ``points`` (3, n, f) [m]
    in lab axes X, Y, Z, ``valid`` (n, f), the file's ``units``."""
    path: str
    labels: list
    rate: float
    points: np.ndarray
    valid: np.ndarray
    units: str


def check_c3d_header(path, raw: bytes) -> dict:
    """The counts of a C3D header, checked against the file's bytes.

    Parameters
    ----------
    path : str or Path
        For messages.
    raw : bytes
        The whole file.

    Returns
    -------
    dict
        ``points``, ``frames``, ``processor``, ``float`` (storage), ``data_start`` [block].

    Raises
    ------
    InputError
        Not a C3D file, an unknown processor type, or fewer bytes than the header announces.
    """
    if len(raw) < 1024 or raw[1] != 0x50:
        raise InputError("not a C3D file (no C3D signature 0x50 in byte 2 of the header)",
                         file=path)
    param_block = raw[0]
    if param_block < 2 or (param_block - 1) * 512 + 4 > len(raw):
        raise InputError(f"damaged C3D header: parameter section at block {param_block} of "
                         f"a {len(raw)}-byte file", file=path)
    processor = raw[(param_block - 1) * 512 + 3]
    if processor not in _PROCESSORS:
        raise InputError(f"damaged C3D parameter section: processor type {processor} (a C3D "
                         "file has 84 Intel, 85 DEC or 86 MIPS)", file=path)
    endian = ">" if processor == 86 else "<"
    points, analog, first, last = struct.unpack(endian + "4H", raw[2:10])
    if processor == 85:        # DEC (VAX F) float: the sign bit is the top bit of byte 14
        scale_negative = bool(raw[13] & 0x80)
    else:
        scale_negative = struct.unpack(endian + "f", raw[12:16])[0] < 0
    data_start = struct.unpack(endian + "H", raw[16:18])[0]
    if last < first:
        raise InputError(f"damaged C3D header: last frame {last} before first frame {first}",
                         file=path)
    frames = last - first + 1
    word = 4 if scale_negative else 2
    need = (max(data_start, 1) - 1) * 512 + frames * (4 * points + analog) * word
    if data_start < 2 or need > len(raw):
        raise InputError(f"truncated or damaged C3D file: its header announces {frames} frames "
                         f"of {points} markers (data from block {data_start}, {need} bytes), "
                         f"the file has {len(raw)} bytes", file=path)
    return {"points": points, "frames": frames, "processor": _PROCESSORS[processor],
            "float": scale_negative, "data_start": data_start}


# The child's program: only ezc3d and numpy, arrays out through an .npz file.
_CHILD = r"""
import sys
try:
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (int(sys.argv[3]), int(sys.argv[3])))
except (ImportError, ValueError, OSError):
    pass
import numpy as np
try:
    import ezc3d
except ImportError:
    sys.exit(3)
c = ezc3d.c3d(sys.argv[1])
p = c["parameters"]["POINT"]
labels = [str(s) for s in p["LABELS"]["value"]]
units = [str(s) for s in p["UNITS"]["value"]] if "UNITS" in p else []
rate = float(np.ravel(c["header"]["points"]["frame_rate"])[0])
pts = np.asarray(c["data"]["points"], dtype=float)
res = np.asarray(c["data"]["meta_points"]["residuals"], dtype=float) \
    if "meta_points" in c["data"] else np.zeros((1,) + pts.shape[1:])
np.savez(sys.argv[2], labels=np.array(labels, dtype=str), units=np.array(units, dtype=str),
         rate=rate, points=pts, residuals=res)
"""


def read_c3d_markers(path) -> C3DMarkers:
    """The marker trajectories of a C3D file, positions in m (see the module docstring).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    C3DMarkers

    Raises
    ------
    InputError
        One line naming the file: not readable, not a C3D file, damaged, no markers, units
        other than mm, cm, dm, m, or ezc3d missing (how to install it).
    """
    path = Path(path)
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise InputError("file not found", file=path) from None
    except OSError as err:
        raise InputError(f"cannot read C3D file: {err.strerror}", file=path) from None
    if not path.is_file():
        raise InputError("C3D file is not a regular file", file=path)
    if size > MAX_C3D_BYTES:
        raise InputError(f"C3D file is larger than {MAX_C3D_BYTES // 1_000_000} MB", file=path)
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise InputError(f"cannot read C3D file: {err.strerror}", file=path) from None
    check_c3d_header(path, raw)
    with tempfile.TemporaryDirectory(prefix="ski_ocp_c3d_") as tmp:
        out = Path(tmp) / "markers.npz"
        try:
            # -P: the working folder is not put on the child's module path
            proc = subprocess.run([sys.executable, "-P", "-c", _CHILD, str(path), str(out),
                                   str(READ_MEMORY_BYTES)], capture_output=True,
                                  timeout=READ_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            raise InputError(f"damaged C3D file: the reader (ezc3d) did not finish within "
                             f"{READ_TIMEOUT_S:g} s", file=path) from None
        if proc.returncode == 3:
            raise InputError(INSTALL_HINT, file=path)
        if proc.returncode != 0 or not out.exists():
            last = proc.stderr.decode("utf-8", "replace").strip().splitlines()
            if proc.returncode < 0:
                why = f"it crashed ({_signal_name(-proc.returncode)})"
            else:
                why = last[-1][:200] if last else "no output"
            raise InputError(f"damaged C3D file: the reader (ezc3d) failed: {why}", file=path)
        with np.load(out) as z:
            labels = [str(s) for s in z["labels"]]
            units = [str(s) for s in z["units"]]
            rate = float(z["rate"])
            pts, res = z["points"], z["residuals"]
    if not labels or pts.ndim != 3 or pts.shape[1] == 0 or pts.shape[2] == 0:
        raise InputError("the C3D file has no marker data", file=path)
    if pts.shape[0] < 3 or pts.shape[1] != len(labels):
        raise InputError(f"damaged C3D file: {pts.shape[1]} markers for {len(labels)} labels",
                         file=path)
    if not (math.isfinite(rate) and rate > 0):
        raise InputError(f"C3D frame rate {rate:g} Hz: must be a positive number", file=path)
    unit = (units[0] if units else "mm").strip().lower()
    if unit not in UNITS_TO_M:
        raise InputError(f"POINT:UNITS {unit!r}: known units {', '.join(UNITS_TO_M)}",
                         file=path, field="POINT:UNITS")
    xyz = pts[:3]
    valid = np.all(np.isfinite(xyz), axis=0) & ~np.all(xyz == 0.0, axis=0)
    if res.shape == (1,) + xyz.shape[1:]:
        valid &= ~(res[0] < 0)
    return C3DMarkers(str(path), labels, rate, xyz * UNITS_TO_M[unit], valid, unit)


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


def _marker_index(markers: C3DMarkers, label: str, role: str) -> int:
    """The index of a label: exact, else the unique label ending in ``:label`` (Vicon writes
    ``Subject:marker``)."""
    if label in markers.labels:
        return markers.labels.index(label)
    hits = [i for i, name in enumerate(markers.labels) if name.split(":")[-1].strip() == label]
    if len(hits) == 1:
        return hits[0]
    shown = ", ".join(markers.labels[:12]) + (" ..." if len(markers.labels) > 12 else "")
    raise InputError(f"no marker {label!r} for the {role} (labels: {shown}); map it with "
                     f"measurement.c3d.markers.{role}", file=markers.path,
                     field=f"markers.{role}")


def _axis(spec: str) -> tuple[int, float]:
    sign = -1.0 if spec.startswith("-") else 1.0
    return "XYZ".index(spec.lstrip("+-").upper()), sign


def _wrap(a, centre=0.0):
    """Angles [rad] into [centre - pi, centre + pi)."""
    return centre + np.mod(np.asarray(a) - centre + math.pi, 2 * math.pi) - math.pi


def sagittal_film(markers: C3DMarkers, mapping: dict | None = None,
                  axes=("X", "Z"), knee: bool = False) -> tuple[np.ndarray, dict, dict]:
    """The film columns of the jumper model from marker trajectories.

    Parameters
    ----------
    markers : C3DMarkers
    mapping : dict, optional
        Marker role (``MARKER_ROLES``) → label in the file; missing roles keep their own name.
    axes : (str, str)
        The lab axes (``X``, ``Y``, ``Z``, optionally with ``-``) pointing forward (the model's
        x) and up (its y).
    knee : bool
        The five-link jumper: the ``knee`` marker is needed too (``KNEE_MARKER_ROLES``) and
        the columns are ``th1..th5``.

    Returns
    -------
    t : array [s]
        Times of the usable frames, the first frame at 0.
    columns : dict
        ``th1..th4`` [rad] (absolute link angles, continuous in time; relative angles
        theta and sigma in [-180, 180) deg, phi in [-45, 315) deg; with the knee ``th1..th5``,
        the ankle th2 - th1, knee th3 - th2 and hip th3 - th4 in [-180, 180) deg, phi =
        th4 - th5 in [-45, 315) deg) and ``x, y`` [m] (ski tail).
    gaps : dict
        ``frames`` in the file, ``samples_dropped``, and ``by_marker``: frames each needed
        marker is missing.
    """
    roles = KNEE_MARKER_ROLES if knee else MARKER_ROLES
    labels = {r: r for r in roles}
    labels.update({r: v for r, v in (mapping or {}).items() if r in roles})
    (ix, sx), (iy, sy) = _axis(axes[0]), _axis(axes[1])
    idx = {role: _marker_index(markers, labels[role], role) for role in roles}
    for a in roles:
        others = [r for r in roles if r != a and idx[r] == idx[a]]
        if others:
            raise InputError(f"the {a} and the {others[0]} are the same marker "
                             f"({markers.labels[idx[a]]!r})", file=markers.path,
                             field=f"markers.{others[0]}")
    frames = markers.points.shape[2]
    ok = np.ones(frames, dtype=bool)
    by_marker = {}
    for role in roles:
        v = markers.valid[idx[role]]
        by_marker[labels[role]] = int(np.sum(~v))
        ok &= v
    keep = np.flatnonzero(ok)
    t = keep / markers.rate

    def plane(role):
        p = markers.points[:, idx[role], keep]
        return sx * p[ix], sy * p[iy]

    xy = {role: plane(role) for role in roles}
    absolute = {}
    for name, (a, b) in (KNEE_LINK_MARKERS if knee else LINK_MARKERS).items():
        dx, dy = xy[b][0] - xy[a][0], xy[b][1] - xy[a][1]
        absolute[name] = np.arctan2(dy, dx)
    cols = {"th1": np.unwrap(absolute["th1"])}
    arms = "th5" if knee else "th4"
    # phi = (torso) - (arms) near 135 deg; the other joints within half a turn
    centres = {name: 0.0 for name in absolute}
    centres[arms] = 3 * math.pi / 4
    previous = "th1"
    for name in list(absolute)[1:]:
        if name == arms:    # the shoulder angle phi = torso - arms, in [-45, 315) deg
            rel = _wrap(cols[previous] - absolute[name], centres[name])
            rel = np.unwrap(rel) if rel.size else rel
            cols[name] = cols[previous] - rel
        else:               # theta = th2 - th1, sigma = th2 - th3 within half a turn
            rel = _wrap(absolute[name] - cols[previous], centres[name])
            rel = np.unwrap(rel) if rel.size else rel
            cols[name] = cols[previous] + rel
        previous = name
    cols["x"], cols["y"] = xy["ski_tail"]
    gaps = {"frames": int(frames), "samples_dropped": int(frames - keep.size),
            "by_marker": by_marker}
    return t, cols, gaps


def write_c3d_markers(path, labels, rate: float, points, units: str = "mm",
                      description: str = "") -> Path:
    """Write marker trajectories as a C3D file with ezc3d (float storage, Intel byte order;
    the same bytes for the same arrays).

    Parameters
    ----------
    path : str or Path
    labels : sequence of str
    rate : float
        Frame rate [Hz].
    points : array (3, n, f)
        Positions [m] in lab axes X, Y, Z; NaN marks a missing sample (written with a negative
        residual, as C3D marks it).
    units : str
        ``POINT:UNITS`` of the file (positions are converted from m).
    description : str
        ``POINT:DESCRIPTIONS`` of every marker (e.g. where the data come from).
    """
    try:
        import ezc3d
    except ImportError:
        raise InputError(INSTALL_HINT, file=path) from None
    points = np.asarray(points, dtype=float)
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [float(rate)]
    c["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    if description:
        c["parameters"]["POINT"]["DESCRIPTIONS"]["value"] = tuple(description for _ in labels)
    data = np.ones((4,) + points.shape[1:])
    data[:3] = np.where(np.isfinite(points), points / UNITS_TO_M[units], 0.0)
    missing = ~np.all(np.isfinite(points), axis=0)
    c["data"]["points"] = data
    residuals = np.zeros((1,) + points.shape[1:])
    residuals[0][missing] = -1.0
    c["data"]["meta_points"]["residuals"] = residuals
    c.add_parameter("POINT", "UNITS", units)
    path = Path(path)
    c.write(str(path))
    return path

"""Result folders: ``solution.json``, ``trajectory.csv`` and extra tables.

A run is first written into a temporary sibling folder and moved into place only when it is
complete, so a crash never leaves a half-written result. A run that did not succeed is kept
apart, in ``<out>.failed/``, and never replaces a good result in ``<out>/``. Figures are not
drawn here (they are derived data, drawn afterwards from the saved folder).
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import errno
import functools
import glob
import json
import os
import platform
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
from datetime import datetime, timezone
from importlib import metadata, util
from pathlib import Path

import numpy as np

from ski_ocp.errors import InputError, read_text_file
from ski_ocp.results.phases import checked_phases
from ski_ocp.results.tables import csv_text, dumps, read_csv, trajectory_text
from ski_ocp.version import __version__

# the distributions whose versions can change a result's numbers or figures
_NUMERIC_DEPENDENCIES = ("numpy", "scipy", "pydantic", "pyyaml", "matplotlib")


def versions() -> dict:
    """Provenance of a result: ski_ocp's version, every dependency that affects the numbers,
    the platform, the date (UTC, ISO 8601) and, run from a git checkout, its revision with a
    ``dirty`` flag for uncommitted changes (left out when git or the checkout is absent)."""
    out = {"ski_ocp": __version__, "casadi": _casadi_version(), "ipopt": ipopt_version(),
           "python": platform.python_version()}
    for dist in _NUMERIC_DEPENDENCIES:
        out[dist] = _version_of(dist)
    out["numpy"] = out["numpy"] or np.__version__
    out["platform"] = platform.platform()
    out["machine"] = platform.machine()
    out["date_utc"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
    if _GIT_LOOKUP:
        _GIT_LOOKUP[0].join()     # started by git_revision_in_background
    rev = git_revision()
    if rev is not None:
        out["git"] = rev
    return out


@functools.lru_cache(maxsize=1)
def git_revision() -> dict | None:
    """``{"revision": sha, "dirty": bool}`` of the checkout this package runs from, or None
    (installed from a wheel, no git, not a checkout of ski_ocp, or git too slow)."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists() or shutil.which("git") is None:
        return None
    env = dict(os.environ, GIT_OPTIONAL_LOCKS="0")   # never take the index lock of a checkout

    def git(*args):
        res = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                             timeout=10, env=env, stdin=subprocess.DEVNULL)
        return res.stdout.strip() if res.returncode == 0 else None
    try:
        top = git("rev-parse", "--show-toplevel")
        if top is None or Path(top).resolve() != root:
            return None
        sha = git("rev-parse", "HEAD")
        status = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return None
    if not sha:
        return None
    return {"revision": sha, "dirty": bool(status)}


# the thread of git_revision_in_background, if one was started
_GIT_LOOKUP: list = []


def git_revision_in_background() -> None:
    """Start :func:`git_revision` beside the work that follows (a solve), so that writing the
    result does not wait for git; :func:`versions` waits for it, and so does the exit (no git
    outlives the command). Once per process."""
    if not _GIT_LOOKUP:
        _GIT_LOOKUP.append(threading.Thread(target=git_revision, name="ski_ocp-git",
                                            daemon=True))
        _GIT_LOOKUP[0].start()
        atexit.register(_GIT_LOOKUP[0].join)


# the module of a distribution whose name differs
_MODULE_OF = {"pyyaml": "yaml"}


def _version_of(dist: str) -> str | None:
    """The version of a distribution: its module's ``__version__`` where the module is loaded
    (the code that ran; a metadata look-up costs some 10 ms), else its installed metadata;
    None where it is not installed."""
    module = sys.modules.get(_MODULE_OF.get(dist, dist))
    version = getattr(module, "__version__", None)
    if isinstance(version, str):
        return version
    version = _dist_info_version(dist)
    if version is not None:
        return version
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _dist_info_version(dist: str) -> str | None:
    """The version in the name of the distribution's ``NAME-VERSION.dist-info`` folder, in the
    first folder of ``sys.path`` that has one (where importlib.metadata looks first, without
    parsing its METADATA file: some 15 ms a distribution); None where there is none or more
    than one there."""
    want = re.sub(r"[-_.]+", "_", dist).lower()
    for folder in sys.path:
        try:
            names = os.listdir(folder or ".")
        except OSError:
            continue
        found = [n[:-len(".dist-info")].partition("-")[2] for n in names
                 if n.endswith(".dist-info")
                 and re.sub(r"[-_.]+", "_", n.partition("-")[0]).lower() == want]
        if found:
            return found[0] if len(found) == 1 and found[0] else None
    return None


def _casadi_version() -> str | None:
    return _version_of("casadi")


def ipopt_version() -> str:
    """Ipopt's version as bundled in CasADi, read off the shared library's file name (without
    importing CasADi)."""
    spec = util.find_spec("casadi")
    folder = Path(spec.origin).parent if spec is not None and spec.origin else None
    for cand in sorted(folder.glob("libipopt.so.*")) if folder is not None else ():
        parts = cand.name.split(".so.")[-1]
        if parts.count(".") == 2:
            return parts
    return f"unknown (bundled with casadi {_casadi_version()})"


def failed_dir(out: Path) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".failed")


# solution.json says who wrote it: only a folder whose solution.json carries this mark (or, for
# folders written before the mark, ski_ocp's own version stamp) is ever replaced
WRITTEN_BY = "ski_ocp"
# room for ".NAME.tmp-<pid>-<random>" beside NAME within the usual 255-byte name limit
_MAX_NAME_BYTES = 200


def is_result_folder(path: Path) -> bool:
    """True if ``path`` is a folder holding a ``solution.json`` that ski_ocp wrote."""
    sj = Path(path) / "solution.json"
    try:
        if not sj.is_file() or sj.stat().st_size > 50_000_000:
            return False
        data = json.loads(sj.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if not isinstance(data, dict):
        return False
    stamp = data.get("versions")
    return data.get("written_by") == WRITTEN_BY or (isinstance(stamp, dict)
                                                    and "ski_ocp" in stamp)


def output_error(out, message: str, field: str = "--out") -> InputError:
    return InputError(message, file=str(out), field=field)


def check_target(target: Path, owned=is_result_folder, field: str = "--out") -> Path:
    """Check that ski_ocp may write the folder ``target`` (the real path, symlinks followed):
    not the root, not the current folder or one above it, a name short enough, no file or
    foreign non-empty folder in the way (``owned`` says what counts as ours), and a parent
    folder where we can create files. Raises InputError with one line; returns ``target``."""
    target = Path(os.path.realpath(target))
    if os.path.lexists(target) and not os.path.exists(target):
        raise output_error(target, "is a symbolic link that leads nowhere (a loop of links)",
                           field)
    if target == Path(target.anchor):
        raise output_error(target, "is the root folder: give a folder of its own", field)
    cwd = Path.cwd().resolve()
    if target == cwd or target in cwd.parents:
        raise output_error(target, "is the current folder or one above it: give a folder "
                                   "of its own", field)
    if len(os.fsencode(target.name)) > _MAX_NAME_BYTES:
        raise output_error(target, f"folder name too long ({len(os.fsencode(target.name))} "
                                   f"bytes, at most {_MAX_NAME_BYTES})", field)
    try:
        if target.exists():
            if not target.is_dir():
                raise output_error(target, "exists and is not a folder: ski_ocp will not "
                                           "replace it", field)
            if any(target.iterdir()) and not owned(target):
                raise output_error(target, "is a folder that ski_ocp did not write: it is "
                                           "never replaced; choose another folder or empty "
                                           "it yourself", field)
        parent = target.parent
        while not parent.exists():
            parent = parent.parent
        if not parent.is_dir():
            raise output_error(target, f"{parent} is not a folder", field)
        # a trial folder is the only sure test of writability (ACLs, read-only mounts)
        os.rmdir(tempfile.mkdtemp(prefix=".ski_ocp-probe-", dir=parent))
    except OSError as exc:
        raise output_error(target, f"cannot write here: {exc.strerror or exc}", field) from None
    return target


def check_output(out: Path) -> Path:
    """Before a solve: ``out`` and ``<out>.failed`` can both be written (see
    :func:`check_target`); returns the real path of ``out``."""
    target = check_target(out)
    check_target(failed_dir(target))
    return target


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True   # exists, owned by someone else
    return True


def clean_staging(target: Path) -> None:
    """Remove the hidden staging folders (``.NAME.tmp-PID-*``, ``.NAME.old-PID-*``) that a
    killed run left beside ``target``. A run killed right after swapping the folders left the
    previous result at its staging name (marked by :data:`OLD_MARK`): the user's files in it
    are moved into ``target`` first; a run killed between the two renames of the fallback left
    the previous result as ``.old-``: it comes back as ``target``. Folders of a run still alive
    stay (see docs/ARCHITECTURE.md, "Result folders")."""
    target = Path(target)
    if not target.parent.is_dir():
        return
    pattern = "." + glob.escape(target.name) + ".%s-*"
    live = False
    for kind in ("old", "tmp"):
        for p in sorted(target.parent.glob(pattern % kind)):
            pid = p.name.rsplit(f".{kind}-", 1)[1].split("-", 1)[0]
            if pid.isdigit() and int(pid) != os.getpid() and _alive(int(pid)):
                live = True
                continue
            if not pid.isdigit() and time.time() - p.lstat().st_mtime < 3600:
                live = True
                continue   # an older run's name without a pid: only when clearly abandoned
            try:
                if kind == "old" and not target.exists() and p.is_dir():
                    os.replace(p, target)
                elif p.is_dir() and not p.is_symlink() and (
                        kind == "old" or os.path.lexists(p / OLD_MARK)):
                    _carry_over(p, target)   # killed before it moved the user's files over
                    shutil.rmtree(p, ignore_errors=True)
                elif p.is_dir() and not p.is_symlink():
                    shutil.rmtree(p, ignore_errors=True)
            except OSError:
                pass
    if not live:   # a mark left in the folder by a run killed before its swap
        with contextlib.suppress(OSError):
            os.unlink(target / OLD_MARK)


def portable(value):
    """JSON data as result files write it: every path in its text that lies inside the current
    folder relative to it (``results/NAME``, ``ski_ocp/problems/named/data/...``: a committed
    result names no checkout), one inside the home folder as ``~/...`` (the JIT cache), others
    as they are."""
    prefixes = []
    cwd = os.getcwd()
    if cwd != os.sep:
        prefixes.append((cwd.rstrip(os.sep) + os.sep, ""))
    home = os.path.expanduser("~")
    if home not in ("~", os.sep):
        prefixes.append((home.rstrip(os.sep) + os.sep, "~" + os.sep))

    def text(s: str) -> str:
        for prefix, short in prefixes:
            if s == prefix.rstrip(os.sep):
                return "." if not short else "~"
            # a path's start only: not inside another path (/other/work/... stays)
            s = re.sub(r"(?<![\w./~-])" + re.escape(prefix), lambda _: short, s)
        return s

    def walk(v):
        if isinstance(v, str):
            return text(v)
        if isinstance(v, dict):
            return {k: walk(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [walk(x) for x in v]
        return v
    return walk(value)


def save(result, out: Path) -> Path:
    """Write a complete result folder atomically; return where it went.

    Successful runs replace ``out``; failed runs go to ``out.failed`` and leave ``out`` as is.
    A symlink ``out`` is followed (its target is replaced, the link stays); only an empty
    folder or a previous ski_ocp result is ever replaced, and files in it that the new result
    does not write are moved into the new folder, never deleted; the folder gets the user's
    umask.
    Anything in the way, or a folder that cannot be written (a full disk too), is an
    InputError naming the folder.
    """
    out = Path(os.path.realpath(out))
    target = check_target(out if result.success else failed_dir(out))
    staging = None
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        clean_staging(target)
        staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-{os.getpid()}-",
                                        dir=target.parent))
        os.chmod(staging, 0o777 & ~_umask())
        summary = dict(result.summary)
        summary["output"] = str(target)
        summary["written_by"] = WRITTEN_BY
        summary.setdefault("kind", result.kind)
        summary.setdefault("task", result.task)
        summary["success"] = bool(result.success)
        summary.setdefault("versions", versions())
        summary["units"] = result.units
        result.summary["output"] = str(target)
        (staging / "solution.json").write_text(dumps(portable(summary)) + "\n")
        (staging / "trajectory.csv").write_text(trajectory_text(result.columns,
                                                                summary.get("phases") or []))
        for name, table in result.tables.items():
            (staging / name).write_text(csv_text(table))
        _swap_in(staging, target)
    except OSError as exc:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        raise output_error(target, f"cannot write the result: {exc.strerror or exc}") from None
    except BaseException:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        raise
    return target


def _carry_over(old: Path, new: Path) -> None:
    """Move every entry of the previous result folder ``old`` that the new result did not write
    into ``new``: a user's notes or data kept beside a result survive its re-run (files of the
    previous run the new one does not write, e.g. figures in another format, stay too)."""
    for entry in os.scandir(old):
        dest = new / entry.name
        if entry.name != OLD_MARK and not os.path.lexists(dest):
            os.replace(entry.path, dest)


def _link_user_files(old: Path, staging: Path) -> None:
    """Before the swap: hard-link the files (and copy the symbolic links) of the previous
    result that the new one does not write into ``staging``, so that they are in ``--out`` at
    every moment; folders, and files that cannot be linked, are moved after the swap."""
    for entry in os.scandir(old):
        dest = staging / entry.name
        if entry.name == OLD_MARK or os.path.lexists(dest):
            continue
        with contextlib.suppress(OSError):
            if entry.is_symlink():
                os.symlink(os.readlink(entry.path), dest)
            elif entry.is_file(follow_symlinks=False):
                os.link(entry.path, dest, follow_symlinks=False)


# the mark a folder about to be swapped out gets: after the swap the previous result sits at
# the staging name, and a run killed there is told apart from a staging folder by it
OLD_MARK = ".ski_ocp-replaced"
RENAME_EXCHANGE = 2     # linux/fs.h
_AT_FDCWD = -100
# renameat2's number where libc has no wrapper (glibc < 2.28, musl < 1.2.x)
_SYS_RENAMEAT2 = {"x86_64": 316, "amd64": 316, "aarch64": 276, "arm64": 276, "riscv64": 276,
                  "i386": 353, "i686": 353, "armv7l": 382, "armv6l": 382, "ppc64le": 357,
                  "ppc64": 357, "s390x": 347, "loongarch64": 276}
# errno values that say "this system or file system cannot exchange": use the two renames
_NO_EXCHANGE = {errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EPERM,
                errno.EXDEV}


_RENAMEAT2_ARGS = (ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint)


def _libc():
    if sys.platform != "linux":
        return None
    try:
        return ctypes.CDLL(None, use_errno=True)
    except OSError:
        return None


def renameat2_libc():
    """libc's ``renameat2`` (glibc 2.28+) as ``call(olddirfd, old, newdirfd, new, flags) ->
    (result, errno)``, or None."""
    fn = getattr(_libc(), "renameat2", None)
    if fn is None:
        return None
    fn.argtypes, fn.restype = _RENAMEAT2_ARGS, ctypes.c_int

    def call(*a):
        return fn(*a), ctypes.get_errno()
    return call


def renameat2_syscall():
    """The same through ``syscall(SYS_renameat2, ...)`` where libc has no wrapper (older glibc
    and musl); None off Linux or on a machine whose system call number is not known here."""
    number = _SYS_RENAMEAT2.get(platform.machine().lower())
    syscall = getattr(_libc(), "syscall", None)
    if number is None or syscall is None:
        return None
    syscall.restype = ctypes.c_long

    def call(*a):
        res = syscall(ctypes.c_long(number), *(t(v) for t, v in zip(_RENAMEAT2_ARGS, a)))
        return res, ctypes.get_errno()
    return call


@functools.lru_cache(maxsize=1)
def _renameat2():
    return renameat2_libc() or renameat2_syscall()


def exchange(a: Path, b: Path) -> bool:
    """Swap the two existing paths ``a`` and ``b`` in one step (Linux ``renameat2`` with
    ``RENAME_EXCHANGE``): at no moment is either name missing. False where the system or the
    file system cannot (then nothing changed); other failures raise OSError."""
    call = _renameat2()
    if call is None:
        return False
    ctypes.set_errno(0)
    res, err = call(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE)
    if res == 0:
        return True
    if err in _NO_EXCHANGE:
        return False
    raise OSError(err, os.strerror(err), str(b))


def _swap_in(staging: Path, target: Path) -> None:
    """Put ``staging`` in place of ``target``: one atomic exchange of the two folders where the
    system has it (``target`` is never missing), else two renames; then the user's files of the
    previous result are moved over and it is removed. Ctrl-C waits until the swap is done, so an
    interrupt never leaves the result only in a hidden folder."""
    blocked = {signal.SIGINT, signal.SIGTERM}
    try:
        signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
    except (AttributeError, ValueError):
        blocked = None
    try:
        old = None
        if target.exists():
            mark = target / OLD_MARK
            try:
                mark.write_text(f"{os.getpid()}\n")
                marked = True
            except OSError:   # a folder we cannot mark (read-only): the two renames, unmarked
                marked = False
            swapped = False
            if marked:
                try:
                    _link_user_files(target, staging)
                    swapped = exchange(staging, target)
                except BaseException:
                    with contextlib.suppress(OSError):
                        mark.unlink()
                    raise
            if swapped:
                old = staging
            else:
                if marked:
                    mark.unlink()
                old = target.with_name(f".{target.name}.old-{os.getpid()}-"
                                       f"{os.urandom(4).hex()}")
                os.replace(target, old)
                os.replace(staging, target)
        else:
            os.replace(staging, target)
        if old is not None:
            _carry_over(old, target)
            shutil.rmtree(old, ignore_errors=True)
    finally:
        if blocked is not None:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, blocked)


MAX_SUMMARY_BYTES = 50_000_000


def read_summary(path, what: str = "result record") -> dict:
    """A result's ``solution.json`` (or another JSON record ski_ocp writes: a sweep point,
    ``sensitivity.json``): a JSON object; anything else (missing, empty, binary, a special file,
    not JSON, nested too deep) is an InputError naming the file."""
    text = read_text_file(path, what, limit=MAX_SUMMARY_BYTES)
    if not text.strip():
        raise InputError("empty file: not a result record", file=path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"not JSON: {err.msg} (column {err.colno})", file=path,
                         line=err.lineno) from None
    except (ValueError, RecursionError) as err:   # a 5000-digit number, 100000 brackets
        raise InputError(f"not a readable result record: {str(err)[:80]}", file=path) from None
    if not isinstance(data, dict):
        raise InputError("not a result record (the JSON is not an object)", file=path)
    return data


def read_columns(path, need=(), min_rows: int = 2, what: str = "table", finite: bool = True):
    """A table of a result folder (:func:`~ski_ocp.results.tables.read_csv`) with the columns
    ``need``, each finite in every row (unless not ``finite``: a failed iterate's NaN are
    drawn as gaps), and at least ``min_rows`` rows; else an InputError naming the file, the
    column and the line."""
    cols = read_csv(path, what)
    missing = [c for c in need if c not in cols]
    if missing:
        raise InputError(f"no column {', '.join(missing)} (a damaged or foreign {what})",
                         file=path)
    n = len(next(iter(cols.values())))
    if n < min_rows:
        raise InputError(f"{n} row(s) of numbers, at least {min_rows} needed", file=path)
    for c in need if finite else ():
        bad = np.nonzero(~np.isfinite(cols[c]))[0]
        if bad.size:
            raise InputError(f"not finite ({cols[c][bad[0]]}) in row {bad[0] + 1} of {n}: the "
                             f"columns {', '.join(need)} must be finite", file=path, field=c,
                             line=int(bad[0]) + 2)
    return cols


def load(result_dir: Path, need=("t",), finite: bool = True) -> tuple[dict, dict[str, np.ndarray]]:
    """A result folder's ``solution.json`` and ``trajectory.csv``, checked: a folder (not a
    file, FIFO or device), a JSON object, a table of numbers with the columns ``need`` (a
    sequence, or a function of the summary giving one), finite in every row if ``finite``,
    and two rows or more; times ``t`` finite and increasing, the ``phases`` tiling them
    (``results.phases.checked_phases``). Anything else is one InputError naming the folder or
    the file. The trajectory's ``phase`` column is not among the columns returned
    (``tables.read_csv``; the summary's ``phases`` give it again)."""
    result_dir = Path(result_dir)
    try:
        info = os.stat(result_dir)
    except FileNotFoundError:
        raise InputError("not a result folder (no such folder)", file=result_dir) from None
    except OSError as err:
        raise InputError(f"cannot read: {err.strerror}", file=result_dir) from None
    if not stat.S_ISDIR(info.st_mode):
        raise InputError("not a result folder (a file, not a folder)", file=result_dir)
    for name in ("solution.json", "trajectory.csv"):
        if not os.path.lexists(result_dir / name):
            raise InputError(f"not a result folder (no {name})", file=result_dir)
    summary = read_summary(result_dir / "solution.json")
    if callable(need):
        need = need(summary)
    csv_path = result_dir / "trajectory.csv"
    cols = read_columns(csv_path, need, what="trajectory", finite=finite)
    if "t" in cols:
        check_times(cols["t"], csv_path)
        summary["phases"] = checked_phases(summary, cols["t"], result_dir / "solution.json")
    return summary, cols


def check_times(t, path) -> None:
    """A trajectory's times [s]: finite and increasing (equal neighbours allowed, as at a
    phase boundary written twice), else one InputError naming the file, ``t`` and the line."""
    t = np.asarray(t, dtype=float)
    bad = np.nonzero(~np.isfinite(t))[0]
    if bad.size:
        raise InputError(f"not finite ({t[bad[0]]}): times must be finite", file=path,
                         field="t", line=int(bad[0]) + 2)
    down = np.nonzero(np.diff(t) < 0)[0]
    if down.size:
        k = int(down[0]) + 1
        raise InputError(f"time goes back from {t[k - 1]:.6g} s to {t[k]:.6g} s: the times "
                         "must increase", file=path, field="t", line=k + 2)
    if t.size and not t[-1] > t[0]:
        raise InputError(f"the times span no time ({t[0]:.6g} s to {t[-1]:.6g} s)", file=path,
                         field="t")

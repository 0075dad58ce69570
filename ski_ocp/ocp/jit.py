"""JIT compilation of the NLP's interval functions with the system C compiler.

One shared library per set of functions, cached on disk by a hash of their C source; compiled
in the foreground, or beside the solve for later solves (``jit='auto'``), by compiler
processes that never outlive the command (see docs/ARCHITECTURE.md, "Processes").
"""

from __future__ import annotations

import atexit
import ctypes
import hashlib
import os
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import casadi as ca

_COMPILER_CHECKED: dict[str, str | None] = {}


def _find_compiler() -> str | None:
    for cand in [os.environ.get("CC"), "gcc", "cc"]:
        if cand and shutil.which(cand):
            return shutil.which(cand)
    return None


def jit_available() -> tuple[bool, str]:
    """(True, compiler) if a C compiler is found and compiles a trial shared library."""
    cc = _find_compiler()
    if cc is None:
        return False, "no C compiler found (looked for $CC, gcc, cc on PATH)"
    if cc not in _COMPILER_CHECKED:
        with tempfile.TemporaryDirectory() as tmp:
            src = Path(tmp) / "trial.c"
            src.write_text("double trial(double x) { return 2.0 * x; }\n")
            try:
                res = subprocess.run([cc, "-shared", "-fPIC", "-O1", str(src), "-o",
                                      str(Path(tmp) / "trial.so")], capture_output=True,
                                     timeout=60)
                _COMPILER_CHECKED[cc] = None if res.returncode == 0 else res.stderr.decode()[:200]
            except (OSError, subprocess.SubprocessError) as exc:
                _COMPILER_CHECKED[cc] = str(exc)
    err = _COMPILER_CHECKED[cc]
    return (True, cc) if err is None else (False, f"trial compile with {cc} failed: {err}")


def default_cache() -> Path:
    return Path(os.environ.get("SKI_OCP_CACHE", Path.home() / ".cache" / "ski_ocp")) / "jit"


def compile_nlp(solver: ca.Function, key: str, cache: Path, cc: str, flags) -> Path:
    cache.mkdir(parents=True, exist_ok=True)
    target = cache / f"nlp_{key}.so"
    if target.exists():
        return target
    with tempfile.TemporaryDirectory(dir=cache) as tmp:
        name = f"nlp_{key}.c"
        cwd = os.getcwd()
        try:
            os.chdir(tmp)
            solver.generate_dependencies(name)
        finally:
            os.chdir(cwd)
        out = Path(tmp) / f"nlp_{key}.so"
        res = subprocess.run([cc, "-shared", "-fPIC", *flags, str(Path(tmp) / name), "-o",
                              str(out), "-lm"], capture_output=True, timeout=600)
        if res.returncode != 0:
            raise RuntimeError(res.stderr.decode()[:500])
        os.replace(out, target)   # atomic: concurrent solves never load a half-written file
    return target


def library_path(funs: dict, cache: Path, flags) -> Path:
    """Cache file of the compiled ``funs``: a hash of the casadi version, the compiler flags
    and the functions (a sweep over take-off constants shares one library). A function is
    hashed by its serialized expression, except one derived from another of ``funs``
    (``<name>_jac``, ``_grad``, ``_hess`` of ``<name>``: the derivatives, whose serialization
    took most of a solve's start-up), which is hashed by its :func:`_fingerprint`."""
    parts = [ca.__version__, repr(list(flags))]
    for name, f in sorted(funs.items()):
        derived = "_" in name and name.rsplit("_", 1)[0] in funs
        parts.append(f"{name}:{_fingerprint(f) if derived else f.serialize()}")
    digest = hashlib.sha256("".join(parts).encode()).hexdigest()[:20]
    return cache / f"intervals_{digest}.so"


def _fingerprint(f: ca.Function) -> str:
    """What tells two functions derived from the same expression apart without serializing
    them: their inputs' and outputs' names and sparsity, their instruction and free-variable
    counts, and their values at one fixed, generic point (1/(k + 2.5) in input entry k)."""
    text = [f.name(), str(f.n_instructions()), str(f.n_nodes()) if hasattr(f, "n_nodes")
            else ""]
    args = []
    k = 0
    for i in range(f.n_in()):
        sp = f.sparsity_in(i)
        text.append(f"{f.name_in(i)}:{sp.serialize()}")
        n = sp.nnz()
        args.append(ca.DM(sp, [1.0 / (k + j + 2.5) for j in range(n)]))
        k += n
    for i in range(f.n_out()):
        text.append(f"{f.name_out(i)}:{f.sparsity_out(i).serialize()}")
    text += [repr(ca.DM(v).nonzeros()) for v in f.call(args)]
    return "|".join(text)


def _write_sources(funs: dict, where: Path) -> list[Path]:
    """C code of each function in its own translation unit, largest first."""
    sources = []
    for name, f in funs.items():
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(f)
        if name in ("interval", "boundary"):
            # nlpsol differentiates f and g once when it builds its Lagrangian gradient:
            # an external function finds its Jacobian under the name jac_<name>
            jac = f.jacobian()
            ins = jac.mx_in()
            cg.add(ca.Function(f"jac_{f.name()}", ins, jac.call(ins), jac.name_in(),
                               jac.name_out()))
        cg.generate(str(where) + os.sep)
        sources.append(where / f"{name}.c")
    return sorted(sources, key=lambda p: -p.stat().st_size)


def compile_functions(funs: dict, cache: Path, cc: str, flags) -> Path:
    """One shared library with the C code of ``funs`` (casadi Functions), cached on disk (see
    ``library_path``). Each function is compiled concurrently as its own translation unit (the
    interval Hessian dominates), then linked; the library is renamed into place atomically."""
    target = library_path(funs, cache, flags)
    if target.exists():
        return target
    cache.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=cache) as tmp:
        tmp = Path(tmp)
        procs, objects = [], []
        for src in _write_sources(funs, tmp):
            obj = src.with_suffix(".o")
            objects.append(str(obj))
            running = [p for p, _ in procs if p.poll() is None]
            if len(running) >= (os.cpu_count() or 1):
                running[0].wait(timeout=900)
            # compiler messages to a file: a full pipe would block a compiler nobody reads yet
            log = src.with_suffix(".log")
            with log.open("wb") as fh:
                procs.append((subprocess.Popen([cc, "-c", "-fPIC", *flags, str(src), "-o",
                                                str(obj)], stderr=fh), log))
        for p, log in procs:
            if p.wait(timeout=900) != 0:
                raise RuntimeError(log.read_text(errors="replace")[:500])
        out = tmp / "intervals.so"
        res = subprocess.run([cc, "-shared", *objects, "-o", str(out), "-lm"],
                             capture_output=True, timeout=300)
        if res.returncode != 0:
            raise RuntimeError(res.stderr.decode()[:500])
        os.replace(out, target)   # atomic: concurrent solves never load a half-written file
    return target


_STALE_BUILD_S = 1200.0


def _libc_prctl():
    try:
        return ctypes.CDLL("libc.so.6", use_errno=True).prctl
    except (OSError, AttributeError):
        return None


# looked up here, not in the forked child: a dlopen after fork in a threaded process can hang
_PRCTL = _libc_prctl()


def _child_setup():  # pragma: no cover - runs in the forked compiler process
    """A compiler started for a background build dies with its parent (Linux), at low
    priority: it must never outlive the command that started it."""
    try:
        os.nice(10)
    except OSError:
        pass
    if _PRCTL is not None:
        _PRCTL(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


class BackgroundBuild:
    """Compiling one library beside the solve, in compiler processes that are children of this
    one (own process groups, killed with it); :func:`finish_background` waits for or cancels
    them before the command ends. The largest unit compiles alone, the others one after
    another beside it: two cores at most."""

    def __init__(self, target: Path, lock: Path, sources: list[Path], cc: str, flags):
        self.target, self.lock, self.sources = target, lock, sources
        self.cc, self.flags = cc, list(flags)
        self.cancelled = False
        self.error: str | None = None
        self.started = time.monotonic()
        self._procs: list[subprocess.Popen] = []
        self._guard = threading.Lock()
        self.thread = threading.Thread(target=self._run, name="ski_ocp-jit", daemon=True)
        self.thread.start()

    def _spawn(self, args, log: Path):
        with self._guard:
            if self.cancelled:
                return None
            with log.open("wb") as fh:
                p = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=fh, cwd=str(self.lock), start_new_session=True,
                                     preexec_fn=_child_setup)
            self._procs.append(p)
            return p

    def _compile(self, src: Path) -> bool:
        p = self._spawn([self.cc, "-c", "-fPIC", *self.flags, str(src), "-o",
                         str(src.with_suffix(".o"))], src.with_suffix(".log"))
        return p is not None and p.wait() == 0

    def _run(self):
        try:
            first, rest = self.sources[0], self.sources[1:]
            results = {}
            side = threading.Thread(target=lambda: results.update(
                rest=all(self._compile(s) for s in rest)), daemon=True)
            side.start()
            ok = self._compile(first)
            side.join()
            lib = self.lock / "lib.so"
            if ok and results.get("rest", True) and not self.cancelled:
                p = self._spawn([self.cc, "-shared", *[str(s.with_suffix(".o"))
                                                       for s in self.sources],
                                 "-o", str(lib), "-lm"], self.lock / "link.log")
                if p is not None and p.wait() == 0 and not self.cancelled:
                    os.replace(lib, self.target)   # atomic: solves never load half a file
            elif not self.cancelled:
                self.error = "compilation failed"
        except OSError as exc:
            self.error = str(exc)
        finally:
            shutil.rmtree(self.lock, ignore_errors=True)

    @property
    def running(self) -> bool:
        return self.thread.is_alive()

    def cancel(self):
        """Kill the compilers (their whole process groups) and remove the build folder."""
        with self._guard:
            self.cancelled = True
            for p in self._procs:
                if p.poll() is None:
                    try:
                        os.killpg(p.pid, signal.SIGKILL)
                    except OSError:
                        pass
        self.thread.join(timeout=10)
        shutil.rmtree(self.lock, ignore_errors=True)


_BUILDS: list[BackgroundBuild] = []


def _stale(lock: Path) -> bool:
    """A build folder whose process is gone (or that is older than any build takes)."""
    try:
        pid = int((lock / "pid").read_text())
    except (OSError, ValueError):
        pid = None
    if pid is not None:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        except OSError:
            pass
    try:
        return time.time() - lock.stat().st_mtime > _STALE_BUILD_S
    except OSError:
        return True


def compile_in_background(funs: dict, cache: Path, cc: str, flags) -> str:
    """Start compiling ``funs`` beside the solve, for the solves that follow (the next points of
    a sweep, the next run); the library appears in the cache when done. The compilers are this
    process's children: :func:`finish_background` waits for them (or cancels them) before the
    command ends. A ``.building`` directory (mkdir is atomic, with the builder's pid inside)
    keeps concurrent runs from compiling twice."""
    target = library_path(funs, cache, flags)
    cache.mkdir(parents=True, exist_ok=True)
    lock = target.with_suffix(".building")
    try:
        lock.mkdir()
    except FileExistsError:
        if not _stale(lock):
            return f"JIT: {target.name} is being compiled by another run"
        shutil.rmtree(lock, ignore_errors=True)
        lock.mkdir(exist_ok=True)
    (lock / "pid").write_text(str(os.getpid()))
    sources = _write_sources(funs, lock)
    _BUILDS.append(BackgroundBuild(target, lock, sources, cc, flags))
    return f"JIT: compiling {target.name} in the background (beside the solve) for later solves"


def background_running(skip=()) -> bool:
    """True while a background build of this process (other than those in ``skip``) is
    still compiling."""
    return any(b.running for b in _BUILDS if b not in skip)


def background_builds() -> tuple:
    """This process's background builds so far (a command passes them as ``skip`` to
    :func:`finish_background`, so it waits only for the builds it started itself)."""
    return tuple(_BUILDS)


def finish_background(wait: bool = True, on_wait=None, skip=()) -> None:
    """Wait for this process's background builds (``on_wait()`` is called once first if one
    is still running, e.g. to print a progress line) or, with ``wait=False`` or on Ctrl-C,
    cancel them: no compiler outlives the command. Builds in ``skip`` (started before the
    command, by an earlier command of the same process) are left alone."""
    try:
        if wait and background_running(skip):
            if on_wait is not None:
                on_wait()
            for b in [b for b in _BUILDS if b not in skip]:
                while b.running:
                    b.thread.join(timeout=0.2)  # short joins: Ctrl-C is seen at once
    except BaseException:
        wait = False
        raise
    finally:
        if not wait:
            for b in [b for b in _BUILDS if b not in skip]:
                b.cancel()
        _BUILDS[:] = [b for b in _BUILDS if b.running]


atexit.register(finish_background)

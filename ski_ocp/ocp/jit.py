"""JIT compilation of the NLP's interval functions with the system C compiler.

One shared library per set of functions, cached on disk by a hash of their C source; compiled
in the foreground, or in the background for later solves (``jit='auto'``).
"""

from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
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
    """Cache file of the compiled ``funs``: a hash of their serialized expressions, the casadi
    version and the compiler flags (a sweep over take-off constants shares one library)."""
    digest = hashlib.sha256("".join([ca.__version__, repr(list(flags))] + [
        f"{name}:{f.serialize()}" for name, f in sorted(funs.items())]).encode()).hexdigest()[:20]
    return cache / f"intervals_{digest}.so"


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


def compile_in_background(funs: dict, cache: Path, cc: str, flags) -> str:
    """Start compiling ``funs`` in a detached, low-priority process that outlives this one;
    the library appears in the cache when done (for the next solve or the next run). A
    ``.building`` directory (mkdir is atomic) keeps concurrent runs from compiling twice."""
    target = library_path(funs, cache, flags)
    cache.mkdir(parents=True, exist_ok=True)
    lock = target.with_suffix(".building")
    try:
        lock.mkdir()
    except FileExistsError:
        if time.time() - lock.stat().st_mtime < _STALE_BUILD_S:
            return f"JIT: {target.name} is being compiled by another run"
        shutil.rmtree(lock, ignore_errors=True)
        lock.mkdir(exist_ok=True)
    sources = _write_sources(funs, lock)
    q = shlex.quote
    objs = [q(str(src.with_suffix(".o"))) for src in sources]
    compile_ = [f"{q(cc)} -c -fPIC {' '.join(map(q, flags))} {q(str(src))} -o {o}"
                for src, o in zip(sources, objs)]
    # the largest unit alone, the others one after another beside it: two cores at most
    script = (f"( {compile_[0]} ) & ( {' && '.join(compile_[1:]) or 'true'} ) & wait; "
              f"{q(cc)} -shared {' '.join(objs)} -o {q(str(lock / 'lib.so'))} -lm && "
              f"mv -f {q(str(lock / 'lib.so'))} {q(str(target))}; rm -rf {q(str(lock))}")
    nice = ["nice", "-n", "10"] if shutil.which("nice") else []
    subprocess.Popen(nice + ["sh", "-c", script], stdin=subprocess.DEVNULL,
                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                     start_new_session=True, cwd=str(lock))
    return f"JIT: compiling {target.name} in the background for later solves"



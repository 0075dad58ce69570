"""No process outlives a command: the JIT compilers that a first solve starts (``jit: auto``)
are its children; the command waits for them (the library is then in the cache) or, on
Ctrl-C, kills them and removes their build folder."""

from __future__ import annotations

import os
import shutil
import signal
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(shutil.which(os.environ.get("CC") or "gcc") is None
                                and shutil.which("cc") is None, reason="no C compiler")


def _processes_mentioning(text: str) -> list[str]:
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if text in cmd:
            found.append(cmd)
    return found


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_first_solve_leaves_no_compiler_running_and_the_library_compiled(tmp_path, ski_ocp_cli,
                                                                           coarse):
    cache = tmp_path / "cache"
    cli = ski_ocp_cli(["solve", "hubbard1989-optimal", "--set", *coarse("jumper"),
                "--out", str(tmp_path / "run"), "--no-figures"], tmp_path,
               {"SKI_OCP_CACHE": str(cache)})
    code = cli.p.wait(timeout=600)
    for r in cli.readers:
        r.join(timeout=5)
    assert code == 0, "".join(cli.err)
    assert _processes_mentioning(str(cache)) == []
    assert list((cache / "jit").glob("intervals_*.so")), "the library was not finished"
    assert not list((cache / "jit").glob("*.building"))


def _slow_compiler(folder: Path) -> Path:
    """A C compiler that takes a minute over each object file (``cc -c``) and is quick
    otherwise, so that a Ctrl-C always finds the background compilation running."""
    real = shutil.which(os.environ.get("CC") or "gcc") or shutil.which("cc")
    wrapper = folder / "slow-cc"
    wrapper.write_text(f"#!/bin/sh\ncase \"$1\" in -c) sleep 60;; esac\nexec {real} \"$@\"\n")
    wrapper.chmod(0o755)
    return wrapper


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_ctrl_c_while_the_library_compiles_kills_the_compilers(tmp_path, ski_ocp_cli, coarse):
    cache = tmp_path / "cache"
    cli = ski_ocp_cli(["solve", "hubbard1989-optimal", "--set", *coarse("jumper"),
                       "--out", str(tmp_path / "run"), "--no-figures"], tmp_path,
                      {"SKI_OCP_CACHE": str(cache), "CC": str(_slow_compiler(tmp_path))})
    assert cli.wait_until(lambda: _processes_mentioning(str(cache / "jit"))), \
        "no background compiler was seen: " + "".join(cli.err)
    code, _ = cli.stop(signal.SIGINT)
    assert code == 130, "".join(cli.err)
    assert _processes_mentioning(str(cache)) == []
    assert _processes_mentioning(str(tmp_path / "slow-cc")) == []
    assert not list((cache / "jit").glob("*.building"))
    assert not list((cache / "jit").glob("intervals_*.so")), "a killed build left a library"


class _FakeBuild:
    """A background JIT build still compiling, as an earlier command of the same process
    leaves one (the API or a test runner runs several commands in one process)."""

    def __init__(self):
        self.running, self.cancelled = True, False

    def cancel(self):
        self.cancelled, self.running = True, False


def test_a_command_waits_only_for_the_jit_builds_it_started(capsys, monkeypatch):
    """A failing validate after an earlier command's background compile: no 'finishing the
    compiled library' line (the error stays one line) and the earlier build is neither
    waited for nor cancelled by this command."""
    from ski_ocp.app import cli
    from ski_ocp.ocp import jit

    earlier = _FakeBuild()
    monkeypatch.setattr(jit, "_BUILDS", [earlier])
    code = cli.main(["validate", "no-such-problem-anywhere"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "JIT" not in err[0]
    assert earlier.running and not earlier.cancelled

"""Helpers of the command-line tests: a real ``ski-ocp`` process to signal and watch."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


class CliProcess:
    """A ``ski-ocp`` subprocess whose stdout (Ipopt's log) and stderr are read as they come."""

    def __init__(self, args, cwd, env=None):
        env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1", **(env or {}))
        self.p = subprocess.Popen([sys.executable, "-m", "ski_ocp.app.cli", *args], cwd=cwd,
                                  env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True, errors="replace")
        self.out, self.err = [], []
        self.readers = [threading.Thread(target=self._read, args=(s, buf), daemon=True)
                        for s, buf in ((self.p.stdout, self.out), (self.p.stderr, self.err))]
        for r in self.readers:
            r.start()

    @staticmethod
    def _read(stream, buf):
        for line in stream:
            buf.append(line)

    def iterations_seen(self) -> int:
        # Ipopt's iteration lines start with the iteration number
        return sum(1 for ln in self.out if ln[:5].strip().rstrip("r").isdigit()
                   and len(ln.split()) >= 9)

    def wait_until(self, cond, timeout=240):
        t0 = time.time()
        while time.time() - t0 < timeout:
            if cond():
                return True
            if self.p.poll() is not None:
                return False
            time.sleep(0.02)
        return False

    def stop(self, signum):
        self.p.send_signal(signum)
        t0 = time.time()
        try:
            self.p.wait(timeout=120)
        finally:
            if self.p.poll() is None:
                self.p.kill()
        for r in self.readers:
            r.join(timeout=5)
        return self.p.returncode, time.time() - t0



@pytest.fixture
def ski_ocp_cli():
    """``ski_ocp_cli(args, cwd, env=None)`` starts ``python -m ski_ocp.app.cli ARGS``."""
    started = []

    def start(args, cwd, env=None):
        started.append(CliProcess(args, cwd, env))
        return started[-1]
    yield start
    for c in started:   # a failed test leaves no process running
        if c.p.poll() is None:
            c.p.kill()
            c.p.wait(timeout=30)

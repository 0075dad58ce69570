"""Where a sweep's chains run: in this process, on a process pool (``spawn``) or on a Dask
cluster; and the progress bar on stderr."""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import multiprocessing as mp
import signal
import sys
import time

from ski_ocp.app.sweep.chain import run_chain
from ski_ocp.errors import InputError


def _die_with_parent():
    """Pool workers must not outlive a killed sweep (they would keep writing points):
    ask Linux to send them SIGKILL when their parent dies."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is handled by the parent


class _SerialExecutor:
    """workers=1: in this process, chain after chain."""
    name = "serial"

    def __init__(self, on_point):
        self.on_point = on_point

    def run(self, tasks, poll):
        return [run_chain(t, self.on_point) for t in tasks]

    def close(self):
        pass


class _PoolExecutor:
    """A process pool with the 'spawn' start method (no forked Ipopt/CasADi state)."""
    name = "process pool (spawn)"

    def __init__(self, workers):
        self._cf = cf
        self.pool = cf.ProcessPoolExecutor(max_workers=workers,
                                           mp_context=mp.get_context("spawn"),
                                           initializer=_die_with_parent)

    def run(self, tasks, poll):
        futs = [self.pool.submit(run_chain, t) for t in tasks]
        while True:
            done, _ = self._cf.wait(futs, timeout=0.5)
            poll()
            if len(done) == len(futs):
                return [f.result() for f in futs]

    def close(self, kill=False):
        if kill:
            for p in list(getattr(self.pool, "_processes", {}).values()):
                if p.is_alive():
                    p.terminate()
        self.pool.shutdown(wait=not kill, cancel_futures=True)


class _DaskExecutor:
    """The chains as tasks on a Dask distributed cluster."""

    def __init__(self, address, timeout=20.0):
        try:
            from dask.distributed import Client
        except ImportError:
            raise InputError("--scheduler needs dask.distributed (pip install 'dask[distributed]')",
                             field="--scheduler") from None
        try:
            self.client = Client(address, timeout=f"{timeout}s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot connect to the Dask scheduler at {address}: {exc}",
                             field="--scheduler") from None
        self.name = f"dask ({address})"

    def threads(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def run(self, tasks, poll):
        futs = [self.client.submit(run_chain, t, pure=False) for t in tasks]
        try:
            while not all(f.done() for f in futs):
                time.sleep(0.5)
                poll()
            return [f.result() for f in futs]
        finally:
            self.futs = futs

    def close(self, kill=False):
        for f in getattr(self, "futs", []):
            if kill:
                f.cancel()
        self.client.close()


# --------------------------------------------------------------------------- progress
class _Progress:
    """Points done, failed, ETA on stderr (rich); silent when not wanted."""

    def __init__(self, total, already, enabled):
        self.enabled = enabled
        self.done, self.failed = already, 0
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )
        self.bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                            TextColumn("failed {task.fields[failed]}"), TimeElapsedColumn(),
                            TextColumn("ETA"), TimeRemainingColumn(),
                            console=Console(file=sys.stderr), transient=True)
        self.bar.start()
        self.task = self.bar.add_task("sweep", total=total, completed=already, failed=0)

    def update(self, done, failed):
        self.done, self.failed = done, failed
        if self.enabled:
            self.bar.update(self.task, completed=done, failed=failed)

    def close(self):
        if self.enabled:
            self.bar.stop()

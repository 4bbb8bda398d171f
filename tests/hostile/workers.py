"""The harness side of :mod:`hostile.worker`: one long-lived worker process per test session,
a wall-clock timeout per case, SIGINT then SIGKILL for a case that does not end, and a new
worker after a crash.

``Pool.run(request, timeout)`` answers a dict: the worker's answer, or
``{"status": "crashed", "returncode": ...}`` (the process died: an abort is -6),
``{"status": "interrupted", "late": True, "after_sigint_s": ...}`` (it timed out and stopped on
SIGINT; a case that ended on its own just after the timeout keeps its answer, marked late) or
``{"status": "hung", ...}`` (it timed out and did not stop within a second of SIGINT).
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

WORKER = Path(__file__).with_name("worker.py")
#: the worker's address-space cap: above what a short valid run needs (~0.5 GB mapped), far
#: below the machine's memory
RLIMIT_AS = 3 * 2**30
#: how long a case may keep running after SIGINT (the issue: Ctrl-C returns within a second)
SIGINT_GRACE_S = 1.0


class Pool:
    def __init__(self, rlimit_as: int = RLIMIT_AS):
        self.rlimit_as = rlimit_as
        self.proc: subprocess.Popen | None = None
        self.log = tempfile.TemporaryFile()
        self.started = 0

    def _start(self) -> None:
        env = dict(os.environ, HOSTILE_RLIMIT_AS=str(self.rlimit_as), MPLBACKEND="Agg")
        self.proc = subprocess.Popen(
            [sys.executable, str(WORKER)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.log,
            env=env,
            bufsize=0,
        )
        self.started += 1
        self._buf = b""
        ready = self._read(60.0)
        if ready is None or ready.get("status") != "ready":
            raise RuntimeError(f"the hostile worker did not start: {ready}")

    def _read(self, timeout: float) -> dict | None:
        """One answer line, or None on timeout; {"status": "eof"} when the worker died."""
        deadline = time.monotonic() + timeout
        while b"\n" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            r, _, _ = select.select([self.proc.stdout], [], [], left)
            if not r:
                return None
            chunk = os.read(self.proc.stdout.fileno(), 65536)
            if not chunk:
                return {"status": "eof"}
            self._buf += chunk
        line, self._buf = self._buf.split(b"\n", 1)
        return json.loads(line)

    def _kill(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self.proc = None

    def run(self, request: dict, timeout: float) -> dict:
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        t0 = time.monotonic()
        try:
            self.proc.stdin.write((json.dumps(request) + "\n").encode())
        except BrokenPipeError:
            self._kill()
            return self.run(request, timeout)
        ans = self._read(timeout)
        if ans is None:  # still running: Ctrl-C, as a user would
            self.proc.send_signal(signal.SIGINT)
            t_int = time.monotonic()
            ans = self._read(SIGINT_GRACE_S + 0.25)
            waited = time.monotonic() - t_int
            if ans is None or ans.get("status") == "eof":
                self._kill()
                return {"status": "hung", "timeout_s": timeout, "sigint_ignored_s": waited}
            # "interrupted", or the case's own answer when it ended just after the timeout; a
            # new worker for the next case (no signal left pending, no state of this one)
            self._kill()
            return dict(ans, late=True, after_sigint_s=waited, timeout_s=timeout)
        if ans.get("status") == "eof":
            rc = self.proc.wait()
            self.proc = None
            return {"status": "crashed", "returncode": rc, "stderr": self._tail_log()}
        ans["wall_s"] = time.monotonic() - t0
        return ans

    def _tail_log(self) -> str:
        self.log.seek(0, os.SEEK_END)
        size = self.log.tell()
        self.log.seek(max(0, size - 2000))
        return self.log.read().decode(errors="replace")

    def close(self) -> None:
        if self.proc is not None:
            try:
                self.proc.stdin.close()
                self.proc.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                self._kill()
        self.proc = None

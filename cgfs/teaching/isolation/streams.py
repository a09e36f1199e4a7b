"""A child's five pipes pumped with one selector: stdin written, stdout, stderr, the reply and set-up pipes read.

Each stream is bounded as it is read (:class:`~.limits.Limits`), the reply
pipe to :data:`~.limits.REPLY_BYTES`; the child's exit is seen through a
pidfd where the kernel has one, and a job with a cgroup is stopped here the
moment its CPU time passes its limit.
"""

from __future__ import annotations

import os
import selectors
import subprocess
import time

from . import cgroups
from .limits import REPLY_BYTES, Limits

_CPU_POLL_S = 0.25  # how often a job's cgroup CPU time is read against its limit


class Streams:
    """The child's stdin, stdout, stderr, reply and set-up pipes, pumped with one selector."""

    def __init__(self, proc: subprocess.Popen, request: bytes, reply_r: int, setup_r: int, limits: Limits,
                 group: cgroups.JobGroup | None = None):  # fmt: skip
        self.proc = proc
        self.request = memoryview(request)
        self.limits = limits
        self.group = group
        self.stopped = None  # "cpu" once the job's cgroup passed its CPU limit
        self.stdout = bytearray()
        self.stderr = bytearray()
        self.reply = bytearray()
        self.setup = bytearray()
        self.stdout_total = self.stderr_total = 0
        self.reply_times: list[tuple[int, float, float | None]] = []
        self.selector = selectors.DefaultSelector()
        self.pidfd = None
        try:
            self.pidfd = os.pidfd_open(proc.pid)
            self.selector.register(self.pidfd, selectors.EVENT_READ, "exit")
        except (AttributeError, OSError):
            pass  # old kernel: poll instead
        self.selector.register(proc.stdout.fileno(), selectors.EVENT_READ, "stdout")
        self.selector.register(proc.stderr.fileno(), selectors.EVENT_READ, "stderr")
        self.selector.register(reply_r, selectors.EVENT_READ, "reply")
        self.selector.register(setup_r, selectors.EVENT_READ, "setup")
        self.readers = 4
        os.set_blocking(proc.stdin.fileno(), False)
        if request:
            self.selector.register(proc.stdin.fileno(), selectors.EVENT_WRITE, "stdin")
        else:
            proc.stdin.close()
        self.exited = None

    def pump(self, deadline: float, until_closed: bool = False):
        """Move data until the child exits (returns its wait4 status), or a limit or ``deadline`` (None)."""
        while True:
            if until_closed and self.readers == 0:
                return self.exited
            if not until_closed and self.exited is not None:
                return self.exited
            left = deadline - time.monotonic()
            if left <= 0:
                return self.exited if until_closed else None
            wait = left if self.pidfd is not None else min(left, 0.01)
            if self.group is not None and not until_closed:
                wait = min(wait, _CPU_POLL_S)
            for key, _ in self.selector.select(wait):
                self._event(key)
            if self.pidfd is None and self.exited is None:
                self._reap(os.WNOHANG)
            if self.group is not None and self.exited is None and not until_closed:
                if self.group.cpu_seconds() >= self.limits.cpu_s:  # the whole job's CPU, all its processes
                    self.stopped = "cpu"
                    return None

    def _event(self, key):
        what = key.data
        if what == "exit":
            self.selector.unregister(key.fd)
            self._reap(0)
        elif what == "stdin":
            try:
                sent = os.write(key.fd, self.request[:65536])
                self.request = self.request[sent:]
            except (BrokenPipeError, OSError):
                self.request = self.request[:0]
            if not self.request:
                self.selector.unregister(key.fd)
                self.proc.stdin.close()
        else:
            chunk = os.read(key.fd, 1 << 16)
            if not chunk:
                self.selector.unregister(key.fd)
                self.readers -= 1
                return
            if what == "reply":
                self.reply += chunk[: max(0, REPLY_BYTES - len(self.reply))]
                cpu = self.group.cpu_seconds() if self.group is not None else None
                self.reply_times.append((len(self.reply), time.monotonic(), cpu))
            elif what == "setup":
                self.setup += chunk[: max(0, 4096 - len(self.setup))]
            elif what == "stdout":
                self.stdout_total += len(chunk)
                self.stdout += chunk[: max(0, self.limits.output_bytes - len(self.stdout))]
            else:
                self.stderr_total += len(chunk)
                self.stderr += chunk[: max(0, self.limits.output_bytes - len(self.stderr))]

    def _reap(self, flags: int):
        pid, status_word, rusage = os.wait4(self.proc.pid, flags)
        if pid:
            self.proc.returncode = os.waitstatus_to_exitcode(status_word)  # Popen must not wait again
            self.exited = (status_word, rusage)

    def close(self):
        if self.pidfd is not None:
            os.close(self.pidfd)
        self.selector.close()
        for stream in (self.proc.stdin, self.proc.stdout, self.proc.stderr):
            try:
                stream.close()
            except OSError:
                pass

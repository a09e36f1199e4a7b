"""Running untrusted code in a child process with limits (a minimal first version)."""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass


@dataclass(frozen=True)
class Limits:
    timeout_s: float = 20.0
    cpu_s: int = 60
    memory_mb: int = 768
    max_processes: int = 16
    output_bytes: int = 64_000
    file_bytes: int = 8_000_000


@dataclass(frozen=True)
class SandboxResult:
    status: str
    returncode: int | None
    reply: bytes
    stdout: str
    stderr: str
    seconds: float
    sandbox: str


def probe() -> str:
    return "rlimits"


def run(argv: list[str], request: bytes, limits: Limits = Limits(), *, slot: int = 0) -> SandboxResult:
    read_fd, write_fd = os.pipe()
    env = {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "CGFS_REPLY_FD": str(write_fd)}

    def limit():
        os.setsid()
        resource.setrlimit(resource.RLIMIT_CPU, (limits.cpu_s, limits.cpu_s))
        memory = limits.memory_mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
        resource.setrlimit(resource.RLIMIT_FSIZE, (limits.file_bytes, limits.file_bytes))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="cgfs-child-") as workdir:
        env["HOME"] = workdir
        process = subprocess.Popen(
            argv,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            cwd=workdir,
            env=env,
            preexec_fn=limit,
            pass_fds=(write_fd,),
        )
        os.close(write_fd)
        chunks = []
        reader = threading.Thread(target=lambda: _drain(read_fd, chunks), daemon=True)
        reader.start()
        timed_out = False
        try:
            stdout, stderr = process.communicate(request, timeout=limits.timeout_s)
        except subprocess.TimeoutExpired:
            timed_out = True
            os.killpg(process.pid, signal.SIGKILL)
            stdout, stderr = process.communicate()
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        reader.join(2)
    code = process.returncode
    stderr_text = stderr[: limits.output_bytes].decode("utf-8", "replace")
    if timed_out:
        status = "timeout"
    elif code == 0:
        status = "ok"
    elif "MemoryError" in stderr_text:
        status = "memory"
    else:
        status = "error"
    return SandboxResult(
        status,
        code,
        b"".join(chunks),
        stdout[: limits.output_bytes].decode("utf-8", "replace"),
        stderr_text,
        time.perf_counter() - start,
        "rlimits",
    )


def _drain(fd: int, chunks: list) -> None:
    with os.fdopen(fd, "rb") as f:
        while chunk := f.read(65536):
            chunks.append(chunk)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(0)

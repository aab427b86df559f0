"""Run the real server (``maction serve``, or the same ``app.server.serve`` entry point) on a free port."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[2]
_SERVE = "import sys; from pathlib import Path; from app.server import serve; serve(Path(sys.argv[1]), port=int(sys.argv[2]))"


@dataclass(frozen=True)
class LiveServer:
    url: str
    process: subprocess.Popen[bytes]
    log: Path

    def output(self) -> str:
        return self.log.read_text(encoding="utf-8", errors="replace")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def serve_command(project_dir: Path, port: int) -> list[str]:
    """``maction serve PROJECT --port P`` when the installed CLI has it, else the same entry point directly."""
    maction = shutil.which("maction")
    if maction:
        probe = subprocess.run([maction, "serve", "--help"], capture_output=True, timeout=60, check=False)
        if probe.returncode == 0:
            return [maction, "serve", str(project_dir), "--port", str(port)]
    return [sys.executable, "-c", _SERVE, str(project_dir), str(port)]


@contextmanager
def live_server(project_dir: Path, scratch: Path, timeout: float = 90.0) -> Iterator[LiveServer]:
    """Start the server as a subprocess, wait until it answers, stop it afterwards."""
    port = free_port()
    scratch.mkdir(parents=True, exist_ok=True)
    log = scratch / f"server-{port}.log"
    env = os.environ | {
        "GRADIO_TEMP_DIR": str(scratch / "gradio"),
        "GRADIO_ANALYTICS_ENABLED": "False",
        "PYTHONUNBUFFERED": "1",
    }
    with open(log, "wb") as sink:
        process = subprocess.Popen(
            serve_command(project_dir, port), cwd=REPO, env=env, stdout=sink, stderr=subprocess.STDOUT
        )
    server = LiveServer(f"http://127.0.0.1:{port}", process, log)
    try:
        deadline = time.monotonic() + timeout
        while True:
            if process.poll() is not None:
                raise RuntimeError(f"the server exited with {process.returncode}:\n{server.output()}")
            try:
                if httpx.get(server.url + "/", timeout=2).status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            if time.monotonic() > deadline:
                raise RuntimeError(f"the server did not answer within {timeout:.0f} s:\n{server.output()}")
            time.sleep(0.2)
        yield server
    finally:
        process.terminate()
        try:
            process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=15)

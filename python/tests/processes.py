"""armlab's programs as child processes for the tests, started the way tests/support's
fixtures start them (hil_fixture.hpp, controller_fixture.hpp): on free ports, ready once
they print their address lines."""

from __future__ import annotations

import os
import signal
import subprocess
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ARMLAB_BUILD", REPO / "build"))
CONFIG = REPO / "config" / "rx200.yaml"


def program(relative: str) -> str:
    """A program of the build (ARMLAB_BUILD, default <repo>/build), e.g. "hil/armlab-hil"."""
    # armlab-host is built in host/cli/ since host/ has one folder per room.
    where = [relative] + (["host/cli/armlab-host"] if relative == "host/armlab-host" else [])
    for r in reversed(where):
        if os.access(BUILD / r, os.X_OK):
            return str(BUILD / r)
    raise FileNotFoundError(
        f"{BUILD / where[-1]} is not built: build it (ninja -C {BUILD} {Path(relative).name}) "
        "or set ARMLAB_BUILD to a build folder that has it"
    )


class Process:
    """A child process whose output (stdout and stderr together) is collected line by line."""

    def __init__(self, args: list[str], cwd: Path | None = None) -> None:
        self.args = args
        self._lines: list[str] = []
        self._changed = threading.Condition()
        self.proc = subprocess.Popen(
            args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            text=True, cwd=cwd,
        )
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            with self._changed:
                self._lines.append(line.rstrip("\n"))
                self._changed.notify_all()
        with self._changed:
            self._changed.notify_all()

    def output(self) -> str:
        with self._changed:
            return "\n".join(self._lines)

    def wait_for_line(self, prefix: str, timeout: float) -> str:
        """The rest of the first line that starts with ``prefix``; RuntimeError with the output
        when none comes within ``timeout`` s or the process ends first."""
        deadline = time.monotonic() + timeout
        with self._changed:
            while True:
                for line in self._lines:
                    if line.startswith(prefix):
                        return line[len(prefix):]
                left = deadline - time.monotonic()
                if left <= 0 or (self.proc.poll() is not None and not self._reader.is_alive()):
                    raise RuntimeError(
                        f"{self.args[0]}: no line '{prefix}...' within {timeout} s; output:\n"
                        + "\n".join(self._lines)
                    )
                self._changed.wait(min(left, 0.1))

    def wait_exit(self, timeout: float) -> int:
        code = self.proc.wait(timeout)
        self._reader.join(timeout=2)
        return code

    def stop(self) -> int:
        """SIGTERM, then the exit status (SIGKILL after 10 s)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            return self.wait_exit(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.wait_exit(5)


class Hil:
    """armlab-hil on a pty in ``work`` with its control port (and camera, if asked)."""

    def __init__(self, work: Path, extra: list[str] | None = None) -> None:
        self.link = str(work / "ttyDXL")
        self.process = Process(
            [program("hil/armlab-hil"), "--config", str(CONFIG), "--link", self.link,
             "--control", "127.0.0.1:0", *(extra or [])]
        )
        self.process.wait_for_line("armlab-hil: pty ", 10)
        control = self.process.wait_for_line("armlab-hil: control ", 10)
        self.control_port = int(control.rsplit(":", 1)[1])
        self.camera = ""
        if extra and "--camera" in extra:
            self.camera = self.process.wait_for_line("armlab-hil: camera ", 10).strip()


class ControllerProcess:
    """armlab-controller on ``hil``'s bus, listening on a free loopback port."""

    def __init__(self, hil: Hil, extra: list[str] | None = None) -> None:
        self.process = Process(
            [program("controller/armlab-controller"), "--config", str(CONFIG), "--port", hil.link,
             "--listen", "127.0.0.1:0", *(extra or [])]
        )
        line = self.process.wait_for_line("armlab-controller: listening ", 15)
        self.port = int(line.rsplit(":", 1)[1])
        self.address = f"127.0.0.1:{self.port}"

"""Driving the viewer from a headless browser, for its browser test and its latency benchmark.

`ViewerProcess` runs `src/view.py` as a subprocess and collects its ``viewer-event`` lines; `open_page` opens
the page in headless Chromium (the system's, through playwright; no browser download) with the flags this
machine's closed network needs and software WebGL (SwiftShader), recording console errors.
"""

from __future__ import annotations

import json
import os
import queue
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

from deepcurrents.paths import REPO_ROOT as REPO

# Where Debian's chromium package puts the browser; DEEPCURRENTS_CHROMIUM overrides it.
SYSTEM_CHROMIUM = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")
# Headless Chromium on a machine without a GPU or internet: software WebGL, and no background connections
# (refused here, many at a time, otherwise).
CHROMIUM_FLAGS = ("--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--no-first-run", "--disable-quic", "--disable-dev-shm-usage")
# Console messages of a healthy page that are not errors of ours (software WebGL's performance notes).
BENIGN_CONSOLE = ("GPU stall due to ReadPixels", "THREE.Clock")


def chromium_path() -> str | None:
    """The system Chromium, or None when it is not installed (`make install-browser` installs it)."""
    env = os.environ.get("DEEPCURRENTS_CHROMIUM")
    if env:
        return env if Path(env).is_file() else None
    found = next((p for p in SYSTEM_CHROMIUM if Path(p).is_file()), None)
    return found or shutil.which("chromium")


class ViewerProcess:
    """`python src/view.py ckpt=... port=0` in the background; `events` receives its viewer-event dicts,
    `lines` every line it printed. Use as a context manager (the process is stopped on exit)."""

    def __init__(self, ckpt: str | Path, *args: str, startup_timeout: float = 120.0):
        cmd = [sys.executable, str(REPO / "src" / "view.py"), f"ckpt={ckpt}", "port=0", *args]
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                                     cwd=REPO)
        self.events: queue.Queue = queue.Queue()
        self.lines: list[str] = []
        self.url: str | None = None
        self._ready = threading.Event()
        threading.Thread(target=self._read, daemon=True).start()
        if not self._ready.wait(startup_timeout) or self.url is None:
            self.stop()
            raise RuntimeError("the viewer did not start:\n" + "\n".join(self.lines[-20:]))

    def _read(self) -> None:
        for line in self.proc.stdout:
            line = line.rstrip("\n")
            self.lines.append(line)
            if line.startswith("viewer-event "):
                self.events.put(json.loads(line[len("viewer-event "):]))
            elif line.startswith("viewer: ") and " at http://" in line:
                self.url = line.split(" at ", 1)[1].split()[0]
                self._ready.set()
        self._ready.set()  # the process ended

    def wait_for(self, predicate, timeout: float = 120.0) -> dict:
        """The first event (from now on) for which predicate(event) holds."""
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            if left <= 0:
                raise TimeoutError("no such viewer event; last lines:\n" + "\n".join(self.lines[-10:]))
            try:
                e = self.events.get(timeout=left)
            except queue.Empty:
                continue
            if predicate(e):
                return e

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def open_page(playwright, url: str, width: int = 1400, height: int = 900):
    """(browser, page, console errors list) with the viewer page loaded and its canvas present."""
    browser = playwright.chromium.launch(executable_path=chromium_path(), headless=True, args=list(CHROMIUM_FLAGS))
    page = browser.new_page(viewport={"width": width, "height": height})
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" and not
            any(b in m.text for b in BENIGN_CONSOLE) else None)
    page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
    page.goto(url.replace("localhost", "127.0.0.1"))
    page.wait_for_selector("canvas", timeout=60_000)
    return browser, page, errors


def control(page, label: str):
    """The root element of the control labelled `label`: viser labels each control with a <label for=id>."""
    return page.locator(f"[id='{page.locator('label', has_text=label).first.get_attribute('for')}']")


def slider(page, label: str):
    """The thumb (role=slider) of the slider labelled `label`."""
    return control(page, label).locator("[role=slider]")

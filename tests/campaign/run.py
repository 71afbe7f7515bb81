"""Running ``slides diagnose DESIGN MANIFEST --json`` on written cases, as the external check does.

Each case is one subprocess (the installed ``slides`` command, or ``python -m
slides.cli``), with ``--no-progress`` when the command's help lists it, a timeout per
case, several at once (threads waiting on processes). A case that fails, times out or
prints no JSON becomes a recorded failure with its reason, never an exception that ends
the campaign. Nothing is imported from ``slides``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from . import score
from .measure import DESIGN_FILE


def slides_command(command: str | None = None) -> list[str]:
    """The command that runs the CLI: ``command`` split on spaces, the ``slides`` next to
    this Python, ``slides`` on PATH, or ``python -m slides.cli``."""
    if command:
        return command.split()
    here = Path(sys.executable).with_name("slides")
    if here.exists():
        return [str(here)]
    found = shutil.which("slides")
    return [found] if found else [sys.executable, "-m", "slides.cli"]


def diagnose_options(cmd: list[str], env=None) -> list[str]:
    """``["--no-progress"]`` when ``slides diagnose --help`` offers it, else ``[]``."""
    try:
        out = subprocess.run(
            [*cmd, "diagnose", "--help"], capture_output=True, text=True, timeout=120, env=env
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return []
    return ["--no-progress"] if "--no-progress" in out else []


def run_case(folder, cmd, *, design=DESIGN_FILE, timeout=600.0, extra=(), env=None) -> dict:
    """Diagnose one case folder; returns its verdict (:func:`.score.verdict`)."""
    folder = Path(folder)
    truth = json.loads((folder / "truth.json").read_text(encoding="utf-8"))
    args = [*cmd, "diagnose", str(design), str(folder / "manifest.yaml"), "--json", *extra]
    t0 = time.perf_counter()
    result, error = None, None
    try:
        p = subprocess.run(args, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        error = f"timeout after {timeout:g} s"
    else:
        if p.returncode != 0:
            tail = (p.stderr or p.stdout).strip().splitlines()
            error = f"exit {p.returncode}: {tail[-1] if tail else ''}"
        else:
            try:
                result = json.loads(p.stdout)
            except json.JSONDecodeError as exc:
                error = f"no JSON on stdout ({exc})"
    seconds = time.perf_counter() - t0
    if result is not None:
        (folder / "diagnose.json").write_text(json.dumps(result, indent=1), encoding="utf-8")
    return score.verdict(truth, result, error=error, seconds=seconds)


def run_all(
    folders, *, workers=2, timeout=600.0, command=None, design=DESIGN_FILE, env=None, echo=None
):
    """Diagnose every case folder, ``workers`` at a time; verdicts in the folders' order.

    ``folders`` may be a generator (cases are then written while earlier ones run);
    ``echo`` (callable) gets each verdict as it finishes.
    """
    cmd = slides_command(command)
    extra = diagnose_options(cmd, env)
    lock = threading.Lock()

    def report(job):
        if echo is not None and job.exception() is None:
            with lock:
                echo(job.result())

    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        jobs = []
        for f in folders:
            job = pool.submit(
                run_case, f, cmd, design=design, timeout=timeout, extra=extra, env=env
            )
            job.add_done_callback(report)  # progress while later cases are still written
            jobs.append(job)
    return [job.result() for job in jobs]


def child_env(saved: dict[str, str | None]) -> dict[str, str]:
    """``os.environ`` with the variables in ``saved`` restored to their saved values
    (the generator may pin BLAS threads for itself; diagnose runs as a user runs it)."""
    env = dict(os.environ)
    for k, v in saved.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    return env

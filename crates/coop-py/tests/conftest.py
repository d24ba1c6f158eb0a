"""Shared fixtures: the repository's scenarios and the `coop` CLI to compare
against.

The CLI is found through ``COOP_BIN`` if set; otherwise cargo builds it (a
no-op when it is up to date) and says where it is, so the comparison is
always with the CLI of this source tree; without cargo, ``cargo run``
would not work either and the CLI tests are skipped.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import List

import pytest

REPO = Path(__file__).resolve().parents[3]
SCENARIOS = REPO / "scenarios"

# Hypothesis keeps its files beside this crate (git-ignored there), not in
# whatever directory the tests run from.
os.environ.setdefault("HYPOTHESIS_STORAGE_DIRECTORY", str(Path(__file__).resolve().parents[1] / ".hypothesis"))


def scenario_path(name: str) -> str:
    """``scenarios/NAME.toml`` as a user at the repository root types it
    (tests run there), so that CLI and Python messages name the same path."""
    return f"scenarios/{name}.toml"


# Far more than any child below needs (a few seconds); what a hang meets.
CHILD_TIMEOUT = 240


def run_child(code: str) -> str:
    """Runs `code` in a fresh interpreter at the repository root and returns
    its stdout; fails the test if it exits non-zero or is still running
    after CHILD_TIMEOUT (then killed). For what, gone wrong, would hang
    with the GIL held, beyond any `join(timeout)`: a deadlock, a policy
    that cannot be interrupted."""
    try:
        p = subprocess.run(
            [sys.executable, "-c", textwrap.dedent(code)],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=CHILD_TIMEOUT,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"the child interpreter hung (killed after {CHILD_TIMEOUT} s)")
    assert p.returncode == 0, p.stderr
    return p.stdout


def _cli() -> List[str]:
    env = os.environ.get("COOP_BIN")
    if env:
        return [env]
    if shutil.which("cargo") is None:
        pytest.skip("no COOP_BIN and no cargo to build the coop CLI")
    out = subprocess.run(
        ["cargo", "build", "-q", "-p", "coop-cli", "--message-format=json"],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    if out.returncode == 0:
        for line in out.stdout.splitlines():
            try:
                msg = json.loads(line)
            except ValueError:
                continue
            if msg.get("reason") == "compiler-artifact" and msg.get("executable"):
                if msg["target"]["name"] == "coop":
                    return [msg["executable"]]
    return ["cargo", "run", "-q", "-p", "coop-cli", "--"]


@pytest.fixture(scope="session")
def coop_cli() -> List[str]:
    """The command that runs the `coop` CLI."""
    return _cli()


@pytest.fixture(scope="session")
def run_cli(coop_cli: List[str]):
    """Runs the CLI with arguments; returns the CompletedProcess."""

    def go(*args: str, check: bool = True) -> subprocess.CompletedProcess:
        p = subprocess.run([*coop_cli, *args], capture_output=True, text=True, cwd=Path.cwd())
        if check and p.returncode != 0:
            raise AssertionError(f"coop {' '.join(args)} failed ({p.returncode}): {p.stderr}")
        return p

    return go


@pytest.fixture(autouse=True, scope="session")
def _at_repo_root():
    """Tests run from the repository root, as the README's commands do."""
    old = Path.cwd()
    os.chdir(REPO)
    yield
    os.chdir(old)


@pytest.fixture(autouse=True, scope="session")
def _ctrl_c_is_keyboard_interrupt():
    """The Ctrl-C tests send SIGINT to this process. A shell that starts the
    suite in the background (`cmd &` without job control) ignores SIGINT,
    and Python then installs no handler: restore the usual one."""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield

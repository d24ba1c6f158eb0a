"""The wheel brings the CLI: ``python -m coop`` and the installed ``coop``
command are the same clap CLI as the Rust binary, byte for byte."""

from __future__ import annotations

import subprocess
import sys
import sysconfig
from pathlib import Path

import coop

from conftest import scenario_path


def _py_coop(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "coop", *args], capture_output=True, text=True)


def test_python_m_coop_is_the_cli(run_cli, tmp_path):
    path = scenario_path("low_uncertainty")
    for args in (
        ["validate", path],
        ["run", path, "--steps", "6", "--json", "--seed", "4"],
        ["run", path, "--steps", "6"],
        ["sweep", path, "--steps", "4", "--seeds", "0..3", "--csv"],
    ):
        ours = _py_coop(*args)
        native = run_cli(*args)
        assert ours.returncode == 0, ours.stderr
        assert ours.stdout == native.stdout, args
    # Bad input: the same message and exit code 2.
    bad = _py_coop("validate", path, "--set", "vehicles.sped=3")
    native = run_cli("validate", path, "--set", "vehicles.sped=3", check=False)
    assert (bad.returncode, bad.stderr) == (2, native.stderr)
    assert "did you mean `vehicles.speed`?" in bad.stderr
    # A log written through the wheel's CLI reads back in Python.
    log = tmp_path / "x.mcap"
    assert _py_coop("run", path, "--steps", "5", "-o", str(log)).returncode == 0
    assert coop.read_log(log).steps == 5
    # Unknown subcommands and --version behave as clap's do.
    assert _py_coop("nosuch").returncode == 2
    v = _py_coop("--version")
    assert (v.returncode, v.stdout.strip()) == (0, f"coop {coop.__version__}")


def test_the_installed_coop_command():
    exe = Path(sysconfig.get_path("scripts")) / ("coop.exe" if sys.platform == "win32" else "coop")
    assert exe.exists(), f"pip installs the coop command at {exe}"
    out = subprocess.run([str(exe), "validate", scenario_path("swarm_async")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("scenarios/swarm_async.toml: ok (swarm scenario")

"""Lint and format: ``ruff check`` and ``ruff format --check`` over the code (ruff.toml's rules).

ruff is a pinned dependency (scripts/requirements-core.txt), so a missing ruff is a broken
environment and fails here rather than skipping.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: The trees ruff.toml is written for, relative to the repository root.
TREES = ["ros_ws/src/rotor_sim", "scripts", "tests"]


def _ruff() -> list[str]:
    """The command that runs the venv's ruff: ``python -m ruff``, else the ``ruff`` beside it."""
    if importlib.util.find_spec("ruff") is not None:
        return [sys.executable, "-m", "ruff"]
    beside = Path(sys.executable).with_name("ruff")
    if beside.is_file():
        return [str(beside)]
    pytest.fail(
        f"ruff is not installed for {sys.executable}: run scripts/setup.sh "
        "(or pip install -r scripts/requirements-core.txt)"
    )


def _run(*args: str) -> subprocess.CompletedProcess:
    # from the root, so ruff finds ruff.toml and its per-file patterns match; no cache in the tree
    return subprocess.run(
        [*_ruff(), *args, "--no-cache", *TREES],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )


def _report(r: subprocess.CompletedProcess) -> str:
    version = subprocess.run([*_ruff(), "--version"], capture_output=True, text=True).stdout
    return f"`{' '.join(r.args)}` exited {r.returncode} ({version.strip()}):\n{r.stdout}{r.stderr}"


def test_ruff_check_passes():
    r = _run("check", "--output-format", "full")
    assert r.returncode == 0, _report(r)


def test_ruff_format_check_passes():
    r = _run("format", "--check", "--diff")
    assert r.returncode == 0, (
        _report(r) + "\n(`ruff format ros_ws/src/rotor_sim scripts tests` fixes it)"
    )

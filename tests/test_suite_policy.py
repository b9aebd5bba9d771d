"""The suite's own rules (tests/suite_policy.py) on a scratch suite: an unlisted skip fails the run, a
listed one does not, and a test launching an engine executable without the engine marker fails."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

SAMPLE = """
import subprocess
import pytest

def test_listed():
    pytest.skip("compares the two parsers; runs once")

def test_unlisted():
    pytest.skip("some data set is not there")

def test_launch_without_marker():
    subprocess.run(["lmp", "-h"])

@pytest.mark.engine
def test_launch_with_marker():
    try:
        subprocess.run(["lmp", "-h"])
    except FileNotFoundError:
        pass
"""


def _suite(tmp_path: Path, body: str) -> Path:
    d = tmp_path / "suite"
    d.mkdir()
    for name in ("conftest.py", "suite_policy.py", "engines.py"):
        shutil.copy(HERE / name, d / name)
    (d / "pytest.ini").write_text("[pytest]\nmarkers =\n    engine: starts an engine\n")
    (d / "test_sample.py").write_text(body)
    return d


def _pytest(d: Path, *args: str, env=None):
    import os

    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args],
        cwd=d,
        capture_output=True,
        text=True,
        env={**os.environ, "PATH": "/nonexistent", **(env or {})},
    )


def test_unlisted_skip_fails_the_run_and_is_printed(tmp_path):
    """Reason: a skip not in INTENDED_SKIPS must turn a green run red, and the summary names it."""
    d = _suite(tmp_path, SAMPLE)
    r = _pytest(d, "-k", "listed")
    assert r.returncode == 1, r.stdout
    assert "UNLISTED [1] some data set is not there" in r.stdout
    assert "intended [1] compares the two parsers; runs once" in r.stdout
    assert "1 skip(s) not in INTENDED_SKIPS" in r.stdout


def test_listed_skip_alone_passes_and_warn_mode_does_not_fail(tmp_path):
    """Reason: an intended skip keeps the run green; SKIP_POLICY=warn reports an unlisted one without failing."""
    d = _suite(tmp_path, SAMPLE)
    assert _pytest(d, "-k", "test_listed and not unlisted").returncode == 0
    r = _pytest(d, "-k", "unlisted", env={"SKIP_POLICY": "warn"})
    assert r.returncode == 0 and "UNLISTED [1]" in r.stdout and "not failing" in r.stdout


def test_engine_launch_needs_the_marker(tmp_path):
    """Reason: launching 'lmp' from a test without the engine marker fails naming the marker (the launch is
    refused before any process starts); with the marker the launch goes ahead."""
    d = _suite(tmp_path, SAMPLE)
    r = _pytest(d, "-k", "launch", "-rf")
    assert r.returncode == 1
    assert "test_launch_without_marker starts the engine ['lmp'] but lacks the 'engine' marker" in r.stdout
    assert "1 failed, 1 passed" in r.stdout


def test_every_intended_skip_has_a_reason():
    """Reason: the list of intended skips says why each is intended, and every pattern is a valid regex."""
    import re

    import suite_policy

    assert suite_policy.INTENDED_SKIPS
    for pattern, why in suite_policy.INTENDED_SKIPS.items():
        re.compile(pattern)
        assert len(why) > 30, pattern
    assert suite_policy.intended("compares the two parsers; runs once")
    assert not suite_policy.intended("LAMMPS (lmp) not installed")

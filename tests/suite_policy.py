"""Two suite-wide rules, loaded by tests/conftest.py as pytest hooks.

1. Skips say the truth.  Every skip reason is matched against :data:`INTENDED_SKIPS` (the one list of
   intended skips, each with why it is intended).  The terminal summary prints every skip with its
   reason and whether it is listed; an unlisted skip (an engine or data set that should be there and
   is not, a fixture that lost its data) fails the session.  ``SKIP_POLICY=warn`` prints the same
   summary without failing (for a developer machine lacking an engine; CI never sets it).
2. Markers say the truth.  A test that launches an engine executable (``lmp``, ``liggghts``: directly,
   through an MPI launcher or through inputs/run.py) without the ``engine`` marker fails with a message
   naming the marker (tests/engines.py gives it).  A snakemake run on a simulating preset starts the
   engines in child processes, beyond this check: those tests carry the marker by hand.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

# reason pattern (re.fullmatch on the skip reason) -> why this skip is intended
INTENDED_SKIPS: dict[str, str] = {
    r"compares the two parsers; runs once": "tests/test_postproc_readers.py: the comparison of the compiled and pyarrow parsers is "
    "parametrised by parser like its neighbours but runs once, under the 'c' parameter",
    r"tests the compiled parser itself; runs once": "tests/test_postproc_readers.py: a check of the compiled parser alone, run under the 'c' "
    "parameter only",
}

ENGINE_EXECUTABLES = {"lmp", "liggghts"}
_state = {"item": None, "skips": []}  # current test item; (nodeid, reason, listed) per skip


def intended(reason: str) -> bool:
    """True when ``reason`` is one of :data:`INTENDED_SKIPS`."""
    return any(re.fullmatch(p, reason) for p in INTENDED_SKIPS)


def _skip_reason(report) -> str:
    lr = report.longrepr
    text = lr[2] if isinstance(lr, tuple) and len(lr) == 3 else str(lr)
    return text[len("Skipped: ") :] if text.startswith("Skipped: ") else text


# ------------------------------------------------------------------------- engine check ----
class _EngineCheckedPopen(subprocess.Popen):
    """subprocess.Popen that refuses to start an engine for a test without the engine marker."""

    def __init__(self, args, *a, **kw):
        item = _state["item"]
        if item is not None and item.get_closest_marker("engine") is None:
            argv = [args] if isinstance(args, (str, bytes, os.PathLike)) else list(args)
            names = {Path(os.fsdecode(x)).name for x in argv if isinstance(x, (str, bytes, os.PathLike))}
            hit = names & ENGINE_EXECUTABLES
            if hit:
                raise RuntimeError(
                    f"{item.nodeid} starts the engine {sorted(hit)} but lacks the 'engine' "
                    f"marker (give it with tests/engines.py: @uses(...) or marks(...))"
                )
        super().__init__(args, *a, **kw)


subprocess.Popen = _EngineCheckedPopen


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    _state["item"] = item
    try:
        yield
    finally:
        _state["item"] = None


# --------------------------------------------------------------------------- skip policy ----
def pytest_runtest_logreport(report):
    if report.skipped and not hasattr(report, "wasxfail"):
        reason = _skip_reason(report)
        _state["skips"].append((report.nodeid, reason, intended(reason)))


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    skips = _state["skips"]
    if not skips:
        return
    tr = terminalreporter
    tr.section("skips (intended ones are listed in tests/suite_policy.py)")
    by_reason: dict[tuple[str, bool], list[str]] = {}
    for nodeid, reason, listed in skips:
        by_reason.setdefault((reason, listed), []).append(nodeid)
    for (reason, listed), ids in sorted(by_reason.items(), key=lambda kv: kv[0][1]):
        tr.write_line(f"{'intended' if listed else 'UNLISTED'} [{len(ids)}] {reason}")
        if not listed:
            for i in ids:
                tr.write_line(f"    {i}")
    bad = sum(1 for *_, listed in skips if not listed)
    if bad:
        verdict = "(SKIP_POLICY=warn: not failing)" if os.environ.get("SKIP_POLICY") == "warn" else "-> the run fails"
        tr.write_line(f"{bad} skip(s) not in INTENDED_SKIPS {verdict}", red=True, bold=True)


def pytest_sessionfinish(session, exitstatus):
    bad = [s for s in _state["skips"] if not s[2]]
    if bad and os.environ.get("SKIP_POLICY") != "warn" and exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED

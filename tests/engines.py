"""The one rule by which every test file finds the DEM engines, and the marks of a test that starts one.

* LAMMPS: ``lmp`` next to the running interpreter (the PyPI wheel in the virtual environment), else on
  PATH -- the rule inputs/run.py launches it by;
* LIGGGHTS: ``liggghts`` on PATH (the Debian package).

A test that starts an engine (directly, through inputs/run.py's ``run_deck``, or by running snakemake on
a preset that simulates) carries the ``engine`` marker: ``@uses("lammps")`` gives it the marker and a
skip naming the missing executable; ``marks("liggghts")`` is the same as a list (``pytestmark`` or
``pytest.param(..., marks=...)``).  tests/suite_policy.py checks at run time that a test launching an
engine executable carries the marker.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

ENGINES = ("lammps", "liggghts")
EXECUTABLES = {"lammps": "lmp", "liggghts": "liggghts"}


def exe(engine: str) -> str | None:
    """Path of ``engine``'s executable by the rule above, or None when it is not installed."""
    if engine == "lammps":
        return shutil.which("lmp", path=str(Path(sys.executable).parent)) or shutil.which("lmp")
    if engine == "liggghts":
        return shutil.which("liggghts")
    raise ValueError(f"unknown engine {engine!r}; choose one of {ENGINES}")


def missing_reason(engine: str) -> str:
    """The skip reason of a test whose engine is not installed (not an intended skip: see suite_policy)."""
    where = "next to the interpreter or on PATH" if engine == "lammps" else "on PATH"
    return f"{engine} engine not installed ('{EXECUTABLES[engine]}' not found {where})"


def needs(engine: str) -> pytest.MarkDecorator:
    """Skip unless ``engine`` is installed."""
    return pytest.mark.skipif(exe(engine) is None, reason=missing_reason(engine))


def marks(engine: str) -> list:
    """[engine marker, skip unless installed]: for ``pytestmark`` or ``pytest.param(marks=...)``."""
    return [pytest.mark.engine, needs(engine)]


def uses(engine: str):
    """Decorator: the test starts ``engine`` (engine marker + skip unless installed)."""

    def deco(func):
        return pytest.mark.engine(needs(engine)(func))

    return deco

"""The deck-variable tables of inputs/lammps/README.md and inputs/liggghts/README.md against the decks (no engine)."""

import re
import shutil
from pathlib import Path

import pytest

from inputs import deck_tables, deckvars

ROOT = Path(__file__).resolve().parent.parent
INPUTS = ROOT / "inputs"
_ROW = re.compile(r"^\| `(\w+)` \| ([\w /]+) \| (.*?) \|$", re.MULTILINE)


def _block(text: str) -> str:
    m = re.search(r"<!-- generated:deck_variables -->\n(.*?)<!-- /generated:deck_variables -->", text, re.DOTALL)
    assert m, "no generated:deck_variables block"
    return m.group(1)


def test_readme_tables_are_up_to_date():
    """Reason: the READMEs' deck-variable blocks must be what the decks declare now (run inputs/deck_tables.py)."""
    assert deck_tables.main(["--check"]) == 0


@pytest.mark.parametrize("engine", deck_tables.ENGINES)
def test_every_declared_variable_is_listed_with_its_default(engine):
    """Reason: each row's name, kind and per-deck defaults are those inputs/deckvars.py reads from each deck (the
    launcher's own reading), and every declared variable has a row."""
    text = _block((INPUTS / engine / "README.md").read_text())
    rows = {}
    for name, kind, rest in _ROW.findall(text):
        cells = [c.strip() for c in rest.split(" | ")]
        rows[name] = (kind, cells[: len(deck_tables.SCENES)])
    expected = set()
    for k, scene in enumerate(deck_tables.SCENES):
        declared = deckvars.declared(INPUTS / engine / f"in.{scene}", INPUTS)
        expected |= set(declared)
        for name, var in declared.items():
            assert name in rows, f"{engine} in.{scene}: {name} missing from the README table"
            kind, defaults = rows[name]
            assert var.kind in kind.split(" / ")
            assert defaults[k] == f"`{var.default}`", (engine, scene, name, defaults[k], var.default)
    assert set(rows) == expected
    for name, (_, defaults) in rows.items():
        for k, scene in enumerate(deck_tables.SCENES):
            if defaults[k] == "—":
                assert name not in deckvars.declared(INPUTS / engine / f"in.{scene}", INPUTS)


def test_a_changed_default_makes_the_table_stale(tmp_path):
    """Reason: the check must fail when a deck changes and its README does not: in a copy of inputs/ with
    psi's default of in.hopper set to 45.0 the rendered LAMMPS block differs, and shows 45.0 for the hopper."""
    copy = tmp_path / "inputs"
    shutil.copytree(INPUTS, copy, ignore=shutil.ignore_patterns("__pycache__", "*.md"))
    deck = copy / "lammps" / "in.hopper"
    text = deck.read_text()
    assert "variable psi         index 60.0" in text
    deck.write_text(text.replace("variable psi         index 60.0", "variable psi         index 45.0"))
    readme = (INPUTS / "lammps" / "README.md").read_text()
    stale = deck_tables.render("lammps", readme, copy)
    assert stale != readme
    assert "| `psi` | number | `45.0` | `60.0` |" in stale


def test_a_readme_without_the_block_is_refused():
    """Reason: a README whose markers were lost must not pass silently as up to date."""
    with pytest.raises(SystemExit, match="no <!-- generated:deck_variables --> block"):
        deck_tables.render("liggghts", "# LIGGGHTS decks\n")

"""The documentation describes what is: generated tables agree with the committed result files, and
no tracked text file keeps a diary (sessions, rounds, internal issue numbers, commit hashes, first person)."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HISTORY = [
    re.compile(p, re.IGNORECASE)
    for p in (
        r"\b(this|that|earlier|previous|last|later|next|one|each|development) sessions?\b",
        r"\bsession \d",
        r"\b(first|second|third|fourth|fifth|sixth|seventh|eighth) round\b",
        r"\bround \d",
        r"\bissue \d+\b",
        r"\(issue\b",
        r"\bcommit [0-9a-f]{7,40}\b",
        r"\bof mine\b",
        r"\bI (measured|ran|found|tried)\b",
    )
]


def tracked(*suffixes):
    out = subprocess.run(["git", "-C", str(ROOT), "ls-files"], capture_output=True, text=True, check=True).stdout
    return [ROOT / f for f in out.split() if f.endswith(suffixes)]


def test_readme_tables_agree_with_the_result_files():
    """Reason: README.md's tables are generated from benchmarks/results and tests/fixtures; a stale table
    (results changed, README not regenerated) fails here."""
    rc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "readme_tables.py"), "--check"], capture_output=True, text=True
    )
    assert rc.returncode == 0, rc.stderr


@pytest.mark.parametrize(
    "path", tracked(".md", ".py", ".smk", ".in", ".yaml", ".cfg", ".toml"), ids=lambda p: str(p.relative_to(ROOT))
)
def test_no_diary_in_tracked_text(path):
    """Reason: what changed and why belongs in CHANGELOG.md; every other tracked text says what is."""
    if path.name == "CHANGELOG.md" or "fixtures" in path.parts or path.name == "test_docs.py":
        return
    text = path.read_text(errors="replace")
    hits = [(n + 1, line.strip()) for n, line in enumerate(text.splitlines()) for p in HISTORY if p.search(line)]
    assert not hits, f"{path.relative_to(ROOT)}: {hits[:5]}"


def test_quick_cost_line_sums_the_main_cases_and_all_runs(tmp_path, monkeypatch):
    """Reason: the README's lower bound on the quick preset's wall time is CPU s / cores; by hand, main cases
    100 + 140 = 240 CPU s -> 2 min on 2 cores, with the 120 CPU s lever 360 CPU s -> 3 min."""
    import json

    sys.path.insert(0, str(ROOT / "benchmarks"))
    import readme_tables

    record = {
        "machine": {"cpus": 2},
        "levers": {"hopper60_mu02": {}},
        "runs": [
            {"engine": "lammps", "case": "hopper60", "ranks": 1, "cpu_seconds": 100.0},
            {"engine": "lammps", "case": "hopper60_mu02", "ranks": 1, "cpu_seconds": 120.0},
            {"engine": "liggghts", "case": "shear", "ranks": 1, "cpu_seconds": 140.0},
        ],
    }
    (tmp_path / "run.json").write_text(json.dumps(record))
    monkeypatch.setattr(readme_tables, "FIDELITY", tmp_path)
    text = readme_tables.quick_cost_table()
    assert "| lammps | 2 | 1 | 220 | hopper60 100 | hopper60_mu02 120 |" in text
    assert "the 2 main-case runs 240 CPU s, ≥ 2 min; all 3 runs with the levers 360 CPU s, ≥ 3 min." in text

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

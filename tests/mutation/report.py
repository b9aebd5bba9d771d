#!/usr/bin/env python3
"""Summarise a finished ``mutmut run`` (its state under mutants/) against the committed list of equivalent
mutants: write every surviving mutant with its diff to ``--survivors``, and the counts per module to
``--out`` (JSON: command, date, machine, counts, score).

    PYTHONPATH=.dev-tools python tests/mutation/report.py --out benchmarks/results/mutation.json \
        --survivors tests/mutation/survivors.txt [--listed tests/mutation/listed.json]

tests/mutation/equivalent.txt lists the survivors that are equivalent to the original (no test can tell
them apart), one ``<mutant name>  <reason>`` per line; every other survivor is a gap in the tests.  Exit
status 1 when a survivor is neither killed nor listed there.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EQUIVALENT = ROOT / "tests" / "mutation" / "equivalent.txt"


def load_equivalent(path: Path = EQUIVALENT) -> dict[str, str]:
    """{mutant name: reason} from the equivalent list (``#`` comments and blank lines ignored)."""
    out = {}
    if not path.exists():
        return out
    for line in path.read_text().splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        name, _, reason = line.partition(" ")
        if not reason.strip():
            raise SystemExit(f"{path}: {name} has no reason")
        out[name] = reason.strip()
    return out


def mutant_states() -> dict[str, str]:
    """{mutant name: status} of every mutant mutmut has run (its meta files under mutants/)."""
    os.chdir(ROOT)
    from mutmut.__main__ import SourceFileMutationData, status_by_exit_code, walk_mutatable_files

    states = {}
    for path in walk_mutatable_files():
        m = SourceFileMutationData(path=path)
        m.load()
        for k, v in m.exit_code_by_key.items():
            states[k] = status_by_exit_code[v]
    return states


def states_from_logs(paths) -> dict[str, str]:
    """{mutant name: status} from the result lines (``<emoji> <mutant name>``) of ``mutmut run`` outputs,
    later files winning.  mutmut resets the stored results of a module when it is run again for some of its
    mutants, so the logs of every run are the complete record."""
    import re

    from mutmut.stats import emoji_by_status

    status_by_emoji = {e: st for st, e in emoji_by_status.items()}
    line = re.compile(r"^(\S+) ((?:postproc|ifc)\.\S+__mutmut_\d+)$")
    out = {}
    for path in paths:
        for raw in Path(path).read_text(errors="replace").replace("\r", "\n").splitlines():
            m = line.match(raw.strip())
            if m and m.group(1) in status_by_emoji:
                out[m.group(2)] = status_by_emoji[m.group(1)]
    return out


def diff_of(name: str) -> str:
    """The mutant's diff against the original (what ``mutmut show NAME`` prints)."""
    from mutmut.__main__ import find_mutant, get_diff_for_mutant

    return get_diff_for_mutant(name, path=find_mutant(name).path).strip()


def module_of(name: str) -> str:
    """'postproc.stats' of 'postproc.stats.x_quantile__mutmut_3' (or of a method's 'postproc.cdfs.x\u01c1...')."""
    import re

    return re.split(r"\.x(?:_|\u01c1)", name, maxsplit=1)[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--survivors", required=True)
    ap.add_argument("--listed", default=None, help="tests/mutation/listed.py's JSON, folded into --out")
    ap.add_argument("--command", default="make mutation")
    ap.add_argument("--logs", nargs="*", default=[], help="outputs of the `mutmut run`s, in run order")
    ap.add_argument(
        "--results-out", default=None, help="write '<emoji> <mutant>' per mutant run (readable again with --logs)"
    )
    a = ap.parse_args(argv)
    states = mutant_states()
    states.update(states_from_logs(a.logs))
    equivalent = load_equivalent()
    survived = sorted(k for k, s in states.items() if s == "survived")
    unexplained = [k for k in survived if k not in equivalent]
    stale = sorted(k for k in equivalent if states.get(k) != "survived")
    per_module: dict[str, dict[str, int]] = {}
    for k, s in states.items():
        d = per_module.setdefault(module_of(k), {})
        d[s] = d.get(s, 0) + 1
    with open(a.survivors, "w") as f:
        f.write(
            "# Surviving mutants of the last `make mutation` (tests/mutation/report.py); equivalent ones\n"
            "# are listed with their reason in tests/mutation/equivalent.txt.\n\n"
        )
        for k in survived:
            f.write(f"## {k}  [{'equivalent: ' + equivalent[k] if k in equivalent else 'NOT EXPLAINED'}]\n")
            f.write(diff_of(k) + "\n\n")
    counts = {s: sum(1 for v in states.values() if v == s) for s in sorted(set(states.values()))}
    killed = counts.get("killed", 0) + counts.get("timeout", 0)
    n_eq = len(survived) - len(unexplained)
    scored = killed + counts.get("survived", 0)  # mutants run against covering tests
    for d in per_module.values():
        d["complete"] = "not checked" not in d
    result = {
        "command": a.command,
        "tool": "mutmut 3.8.1 (requirements-dev.txt), configuration in setup.cfg",
        "date": time.strftime("%Y-%m-%d", time.gmtime()),
        "machine": {"platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count()},
        "counts": {**counts, "total": len(states), "equivalent": n_eq, "survived_unexplained": len(unexplained)},
        "score": {
            "killed_over_run": killed / max(scored, 1),
            "killed_over_non_equivalent": killed / max(scored - n_eq, 1),
            "definition": "(killed + timeout) / (killed + timeout + survived - equivalent survivors), "
            "over the mutants that were run ('not checked' ones are not in it)",
        },
        "modules_not_complete": sorted(m for m, d in per_module.items() if not d["complete"]),
        "per_module": per_module,
        "unexplained_survivors": unexplained,
        "equivalent_not_surviving": stale,
    }
    if a.listed and Path(a.listed).exists():
        result["listed_mutations"] = json.loads(Path(a.listed).read_text())
    if a.results_out:
        from mutmut.stats import emoji_by_status

        with open(a.results_out, "w") as f:
            f.write(
                "# status of every mutant run (tests/mutation/report.py --results-out); "
                + ", ".join(f"{e} {st}" for st, e in emoji_by_status.items())
                + "\n"
            )
            for k in sorted(states):
                if states[k] != "not checked":
                    f.write(f"{emoji_by_status.get(states[k], '?')} {k}\n")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result["counts"]), f"score {result['score']['killed_over_non_equivalent']:.3f}")
    for k in unexplained:
        print(f"NOT EXPLAINED: {k}")
    return 1 if unexplained else 0


if __name__ == "__main__":
    sys.exit(main())

"""What a `make reproduce PRESET=<p>` has run so far, and what it cost: the record of an end-to-end run.

    python benchmarks/reproduce_record.py --preset paper --out benchmarks/results/reproduce_paper.json

`make reproduce` appends one ``start`` line when it begins and one ``end`` line when snakemake returns to
``<results_dir>/reproduce_segments.tsv`` (tab-separated: event, UTC time, cores, exit status).  A run that is
killed leaves a ``start`` without an ``end``; the same command resumes it, and each invocation is a segment
here.  The end of an interrupted segment is taken as the newest benchmark file written after its start (the last
job that finished in it), so its wall time is a lower bound and is marked so.

Written: the segments with their wall seconds; for every simulation of the run matrix and of the fidelity levers
(rules/scripts/workflow_lib.py: ``runs``, ``lever_runs``) whether it has finished, with its CPU and wall seconds
from the workflow's benchmark file; the CPU seconds summed per rule over every benchmark file; whether the
report exists.  CPU seconds are snakemake's ``cpu_time`` of each job (user + system of the job's processes).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.machine import cpu_model  # noqa: E402
from rules.scripts import configcheck, workflow_lib  # noqa: E402

SEGMENTS_NAME = "reproduce_segments.tsv"


def parse_time(text: str) -> dt.datetime:
    """A UTC time written by `date -u +%FT%TZ`."""
    return dt.datetime.strptime(text.strip(), "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=dt.UTC)


def read_segments(path: Path) -> list[dict]:
    """[{'start', 'end' | None, 'cores', 'exit' | None}] in order, from the start/end lines of ``path``.
    An ``end`` closes the latest open ``start``.  Raises ValueError naming the file and line of a bad line."""
    segments: list[dict] = []
    if not path.exists():
        return segments
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        fields = line.split("\t")
        try:
            event, when = fields[0], parse_time(fields[1])
            if event == "start":
                segments.append({"start": when, "end": None, "cores": int(fields[2]), "exit": None})
            elif event == "end":
                if not segments or segments[-1]["end"] is not None:
                    raise ValueError("an 'end' without a 'start' before it")
                segments[-1]["end"] = when
                segments[-1]["exit"] = int(fields[3])
            else:
                raise ValueError(f"unknown event {event!r} (allowed: start, end)")
        except (IndexError, ValueError) as exc:
            raise ValueError(f"{path}:{number}: {exc}") from None
    return segments


def newest_benchmark(benchmarks: list[Path], after: dt.datetime, before: dt.datetime | None) -> dt.datetime | None:
    """The newest modification time of a benchmark file in [after, before), None if none."""
    times = []
    for path in benchmarks:
        t = dt.datetime.fromtimestamp(path.stat().st_mtime, tz=dt.UTC)
        if t >= after and (before is None or t < before):
            times.append(t)
    return max(times) if times else None


def record(preset: str, config_paths: list[Path], results: Path | None = None) -> dict:
    cfg = configcheck.resolve(configcheck.load_config(*config_paths), preset)
    results = results if results is not None else ROOT / cfg["results_dir"]
    bench_dir = results / "benchmarks"
    benchmarks = sorted(bench_dir.rglob("*.tsv")) if bench_dir.exists() else []

    segments = read_segments(results / SEGMENTS_NAME)
    out_segments = []
    for i, seg in enumerate(segments):
        nxt = segments[i + 1]["start"] if i + 1 < len(segments) else None
        end, bound = seg["end"], False
        if end is None:
            end, bound = newest_benchmark(benchmarks, seg["start"], nxt), True
        out_segments.append(
            {
                "start_utc": seg["start"].strftime("%Y-%m-%dT%H:%M:%SZ"),
                "end_utc": end.strftime("%Y-%m-%dT%H:%M:%SZ") if end else None,
                "cores": seg["cores"],
                "exit": seg["exit"],
                "interrupted": seg["end"] is None,
                "wall_s": round((end - seg["start"]).total_seconds(), 1) if end else 0.0,
                "wall_is_lower_bound": bound,
            }
        )

    sims = []
    for kind, matrix in (("case", workflow_lib.runs(cfg)), ("lever", workflow_lib.lever_runs(cfg))):
        for engine, case, seed in matrix:
            bench = bench_dir / "simulate" / engine / case / f"seed{seed}.tsv"
            finished = (results / "sim" / engine / case / f"seed{seed}" / "meta.json").exists() and bench.exists()
            cost = workflow_lib.read_benchmark(bench) if finished else None
            sims.append(
                {
                    "engine": engine,
                    "case": case,
                    "seed": seed,
                    "kind": kind,
                    "finished": finished,
                    "cpu_s": cost["cpu_s"] if cost else None,
                    "wall_s": cost["wall_s"] if cost else None,
                }
            )

    per_rule: dict[str, dict] = defaultdict(lambda: {"jobs": 0, "cpu_s": 0.0, "wall_s": 0.0})
    for path in benchmarks:
        cost = workflow_lib.read_benchmark(path)
        if cost is None:
            continue
        rule = path.relative_to(bench_dir).parts[0].removesuffix(".tsv")
        per_rule[rule]["jobs"] += 1
        per_rule[rule]["cpu_s"] = round(per_rule[rule]["cpu_s"] + (cost["cpu_s"] or 0.0), 1)
        per_rule[rule]["wall_s"] = round(per_rule[rule]["wall_s"] + cost["wall_s"], 1)

    done = [s for s in sims if s["finished"]]
    report = results / "report.md"
    return {
        "command": f"python benchmarks/reproduce_record.py --preset {preset}",
        "run_command": f"make reproduce PRESET={preset}" + (" CORES=<cores of each segment>" if out_segments else ""),
        "generated_utc": dt.datetime.now(dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "machine": {"cpus": os.cpu_count(), "cpu_model": cpu_model(), "system": platform.platform()},
        "preset": preset,
        "results_dir": cfg["results_dir"],
        "complete": report.exists() and len(done) == len(sims),
        "report_written": report.exists(),
        "segments": out_segments,
        "wall_s_total": round(sum(s["wall_s"] for s in out_segments), 1),
        "simulations_finished": len(done),
        "simulations_total": len(sims),
        "cpu_s_finished_simulations": round(sum(s["cpu_s"] or 0.0 for s in done), 1),
        "cpu_s_per_rule": dict(sorted(per_rule.items())),
        "simulations": sims,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--config", nargs="+", type=Path, default=[ROOT / "config.yaml"], help="config files, merged")
    ap.add_argument("--results", type=Path, default=None, help="the run's results folder (default: the preset's)")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    try:
        rec = record(args.preset, args.config, args.results)
    except (configcheck.ConfigError, ValueError) as exc:
        print(exc, file=sys.stderr)
        return 1
    tmp = args.out.with_name(args.out.name + ".tmp")
    tmp.write_text(json.dumps(rec, indent=1) + "\n")
    os.replace(tmp, args.out)
    print(
        f"{args.preset}: {rec['simulations_finished']}/{rec['simulations_total']} simulations finished, "
        f"{rec['cpu_s_finished_simulations']} CPU s; {len(rec['segments'])} segment(s), "
        f"{rec['wall_s_total']} s wall; report {'written' if rec['report_written'] else 'not yet'} -> {args.out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

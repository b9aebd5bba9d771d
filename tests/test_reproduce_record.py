"""benchmarks/reproduce_record.py: the record of a (possibly interrupted and resumed) `make reproduce`, made
from a hand-built results folder whose segment times, benchmark rows and finished runs are known."""

import datetime as dt
import json
import os

import pytest

from benchmarks import reproduce_record as rr
from rules.scripts import configcheck, workflow_lib
from tests.preset_support import ROOT

UTC = dt.UTC
HEADER = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"


def bench(path, wall, cpu, when):
    """One snakemake benchmark file (header + row), its mtime set to ``when``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEADER + f"{wall}\t0:00:00\t1\t1\t1\t1\t0\t0\t50\t{cpu}\n")
    stamp = when.timestamp()
    os.utime(path, (stamp, stamp))


def test_segments_closed_open_and_resumed(tmp_path):
    """A finished segment, a killed one (no end line) and its resumption: the killed one ends at the newest
    benchmark file written before the next start, and its wall time is marked a lower bound."""
    results = tmp_path / "results"
    (results).mkdir()
    (results / rr.SEGMENTS_NAME).write_text(
        "start\t2026-01-01T10:00:00Z\t2\n"
        "end\t2026-01-01T10:30:00Z\t2\t1\n"
        "start\t2026-01-01T11:00:00Z\t1\n"
        "start\t2026-01-01T13:00:00Z\t2\n"
        "end\t2026-01-01T14:00:00Z\t2\t0\n"
    )
    cfg = configcheck.resolve(configcheck.load_config(ROOT / "config.yaml"), "tiny")
    (engine, case, seed), second = workflow_lib.runs(cfg)[:2]
    # the first run finished in the killed segment at 11:40; a benchmark after the next start is not its end
    bench(
        results / "benchmarks" / "simulate" / engine / case / f"seed{seed}.tsv",
        2400.0,
        2300.5,
        dt.datetime(2026, 1, 1, 11, 40, tzinfo=UTC),
    )
    (results / "sim" / engine / case / f"seed{seed}").mkdir(parents=True)
    (results / "sim" / engine / case / f"seed{seed}" / "meta.json").write_text("{}")
    # the second has a benchmark row but no meta.json (not published): not finished
    bench(
        results / "benchmarks" / "simulate" / second[0] / second[1] / f"seed{second[2]}.tsv",
        10.0,
        9.0,
        dt.datetime(2026, 1, 1, 13, 30, tzinfo=UTC),
    )
    bench(results / "benchmarks" / "ifc.tsv", 5.0, 4.5, dt.datetime(2026, 1, 1, 13, 10, tzinfo=UTC))

    rec = rr.record("tiny", [ROOT / "config.yaml"], results)
    walls = [s["wall_s"] for s in rec["segments"]]
    assert walls == [1800.0, 2400.0, 3600.0]  # 30 min; 11:00 -> 11:40; 1 h
    assert [s["interrupted"] for s in rec["segments"]] == [False, True, False]
    assert [s["wall_is_lower_bound"] for s in rec["segments"]] == [False, True, False]
    assert [s["exit"] for s in rec["segments"]] == [1, None, 0]
    assert rec["wall_s_total"] == 7800.0
    assert rec["simulations_total"] == len(workflow_lib.runs(cfg)) + len(workflow_lib.lever_runs(cfg))
    assert rec["simulations_finished"] == 1
    assert rec["cpu_s_finished_simulations"] == 2300.5
    assert rec["cpu_s_per_rule"]["simulate"] == {"jobs": 2, "cpu_s": 2309.5, "wall_s": 2410.0}
    assert rec["cpu_s_per_rule"]["ifc"] == {"jobs": 1, "cpu_s": 4.5, "wall_s": 5.0}
    assert rec["complete"] is False and rec["report_written"] is False
    json.dumps(rec)  # serialisable as written


@pytest.mark.parametrize(
    "text, line, words",
    [
        ("end\t2026-01-01T10:30:00Z\t2\t0\n", 1, "without a 'start'"),
        ("start\t2026-01-01T10:00:00Z\t2\nbegin\t2026-01-01T10:30:00Z\t2\n", 2, "unknown event 'begin'"),
        ("start\t10:00\t2\n", 1, "does not match format"),
        ("start\t2026-01-01T10:00:00Z\n", 1, "index"),
    ],
)
def test_bad_segment_lines_name_file_and_line(tmp_path, text, line, words):
    path = tmp_path / rr.SEGMENTS_NAME
    path.write_text(text)
    with pytest.raises(ValueError) as info:
        rr.read_segments(path)
    assert f"{path}:{line}:" in str(info.value) and words in str(info.value)


def test_no_segments_file_is_an_empty_record(tmp_path):
    assert rr.read_segments(tmp_path / rr.SEGMENTS_NAME) == []

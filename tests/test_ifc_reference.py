"""The command's outputs equal a stored reference, and the shortcuts behind its speed are exact.

The reference (tests/fixtures/ifc_reference, see its README) holds distributions.csv and
summary.json of an independent earlier implementation of the exact method on a 5 deg cell-centred
grid and a 2 deg node grid (every degenerate line).  The counts are exact integers, so the
comparison is byte for byte; summary.json is compared without its timings.
"""

import gzip
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ifc import constraints as cs
from ifc import pairs
from ifc.model import run_model, set_samples, tidy_csv

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "tests" / "fixtures" / "ifc_reference"


def _without_seconds(d):
    if isinstance(d, dict):
        return {k: _without_seconds(v) for k, v in d.items() if k != "seconds"}
    return d


@pytest.mark.parametrize("name, step, sampling", [("step5_centred", 5, "centred"), ("step2_nodes", 2, "nodes")])
def test_command_outputs_equal_reference(tmp_path, name, step, sampling):
    out = tmp_path / name
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "ifc",
            "--step",
            str(step),
            "--sampling",
            sampling,
            "--map-step",
            "2",
            "--out",
            str(out),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    ref = FIXTURES / name
    assert (out / "distributions.csv").read_bytes() == gzip.decompress((ref / "distributions.csv.gz").read_bytes())
    got = json.loads((out / "summary.json").read_text())
    want = json.loads((ref / "summary.json").read_text())
    assert _without_seconds(got) == _without_seconds(want)
    assert (out / "fig2.png").stat().st_size > 0 and (out / "fig3.png").stat().st_size > 0


@pytest.mark.parametrize("name, step, sampling", [("step5_centred", 5, "centred"), ("step2_nodes", 2, "nodes")])
def test_run_model_equals_reference(name, step, sampling):
    """The same reference, in-process: run_model's tidy table (written by tidy_csv) and its summary, without the
    timings (every key of the summary and of each set is in the reference; the timings are present)."""
    res = run_model(float(step), sampling)
    ref = FIXTURES / name
    assert tidy_csv(res.columns) == gzip.decompress((ref / "distributions.csv.gz").read_bytes()).decode()
    got = json.loads(json.dumps(res.summary))
    assert _without_seconds(got) == _without_seconds(json.loads((ref / "summary.json").read_text()))
    assert all("seconds" in got[k] for k in ("none", "angles", "forces", "both")) and "seconds" in got


def test_csv_writer_equals_pandas():
    res = run_model(5.0, "nodes")
    assert tidy_csv(res.columns) == res.table.to_csv(index=False)


@pytest.mark.parametrize("step, sampling", [(5.0, "nodes"), (2.0, "centred")])
@pytest.mark.parametrize(
    "cset",
    [
        cs.standard_sets()["none"],
        cs.standard_sets()["angles"],
        cs.ConstraintSet("soft", angles=True, forces=False, min_separation=30.0),
    ],
)
def test_negative_c_reuses_positive_delta_exactly(step, sampling, cset):
    """Sets without a force constraint: delta of the c < 0 samples, counted directly, equals the
    c > 0 counts that pair_counts reuses (the swap moves beta1 + beta2 by 0 or +-180)."""
    s = set_samples(cs.configurations(step, sampling), cset)
    d_pos, _ = pairs.pair_histograms_exact(s.pair_samples(1))
    d_neg, a_neg = pairs.pair_histograms_exact(s.pair_samples(-1))
    np.testing.assert_array_equal(d_neg, d_pos)
    _, a_only = pairs.pair_histograms_exact(s.pair_samples(-1), delta_method=None)
    np.testing.assert_array_equal(a_only, a_neg)


@pytest.mark.parametrize("nq, n", [(1, 1), (7, 300), (300, 7), (500, 500), (2000, 50)])
def test_prefix_label_counts_strategies_equal_direct_count(nq, n):
    """Every strategy of the exact prefix count gives the integer counts of a direct loop."""
    rng = np.random.default_rng(nq * 1000 + n)
    L = 9
    aq, ai = rng.integers(0, L, nq), rng.integers(0, L, n)
    m = rng.integers(0, n + 1, nq)
    m[: min(3, nq)] = [0, n, n][: min(3, nq)]
    direct = np.zeros(2 * L - 1)
    for k in range(nq):
        np.add.at(direct, aq[k] + ai[: m[k]], 1)
    for strategy in (None, "rows", "swap", "blocks"):
        np.testing.assert_array_equal(pairs._prefix_label_counts(aq, m, ai, L, strategy), direct)


@pytest.mark.parametrize(
    "strategy, chunks", [("rows", False), ("swap", False), ("blocks", False), ("blocks", True), ("rows", True)]
)
def test_lattice_strategies_equal_bruteforce(monkeypatch, strategy, chunks):
    """Whole delta counts with each prefix strategy forced (and tiny blocks/chunks) equal the
    4D brute force on node grids (on-lattice ties such as beta = 45, 90 and r = 0)."""
    orig = pairs._prefix_label_counts
    monkeypatch.setattr(
        pairs, "_prefix_label_counts", lambda aq, m, ai, L, strategy_=None: orig(aq, m, ai, L, strategy)
    )
    if chunks:
        monkeypatch.setattr(pairs, "BAND_CHUNK", 50)
        monkeypatch.setattr(pairs, "ROW_CHUNK", 3)
    for name, step in (("none", 5.0), ("both", 2.0), ("angles", 5.0)):
        s = set_samples(cs.configurations(step, "nodes"), cs.standard_sets()[name])
        ps = s.pair_samples(1)
        np.testing.assert_array_equal(pairs.pair_histograms_exact(ps)[0], pairs.pair_histograms_bruteforce(ps)[0])

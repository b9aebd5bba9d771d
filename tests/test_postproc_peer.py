"""--layout fcf against the Force Chain Finder's own output (tests/fixtures/peer, see its README).

Tolerances: the tool prints 6 significant digits, so minor stress is compared to 2e-5
relative and minor axes to 1 - |cos| <= 1e-5; chain membership by the Jaccard index of
chain-member ids per snapshot (exactly 1 here: with the tool's conventions its recursive
search and our connected components select the same particles)."""

import os
from pathlib import Path

import pytest

from postproc.peer import compare_with_fcf

# the vendored copy (tests/fixtures/peer, see its README); POSTPROC_PEER_DIR overrides
PEER = Path(os.environ.get("POSTPROC_PEER_DIR", Path(__file__).resolve().parent / "fixtures" / "peer"))


@pytest.mark.parametrize("T", [0, 500, 1000, 1500, 2000])
@pytest.mark.parametrize("alpha,sub", [(90.0, "alpha_pi_2"), (45.0, "alpha_pi_4")])
def test_compression_matches_tool(T, alpha, sub):
    """Reason: 415-sphere quasi-2D compression, alpha = pi/2 and pi/4, every snapshot."""
    c = PEER / "compression_2d"
    r = compare_with_fcf(
        str(c / f"post/pair{T}.txt"),
        str(c / f"post/compress{T}.liggghts"),
        str(c / sub / f"forceChains_{T}.csv"),
        alpha,
    )
    assert r["jaccard"] == 1.0, (r["only_mine"], r["only_tool"])
    assert r["n_chains_mine"] == r["n_chains_tool"]
    if r["n_tool"]:
        assert r["max_rel_minor_stress"] <= 2e-5
        assert r["max_axis_1_minus_cos"] <= 1e-5


def test_fabricated_alpha_pi_exact():
    """Reason: the hand-made 9-disk case at alpha = pi matches the tool exactly."""
    f = PEER / "fabricated"
    r = compare_with_fcf(
        str(f / "pair_test_1.txt"), str(f / "test_1.liggghts"), str(f / "alpha_pi" / "forceChains.csv"), 180.0
    )
    assert r["jaccard"] == 1.0 and r["n_tool"] == 8
    assert r["max_rel_minor_stress"] <= 2e-5 and r["max_axis_1_minus_cos"] <= 1e-5


def test_fabricated_alpha_pi_2_explained(tmp_path):
    """Reason: the alpha = pi/2 CSV of the fabricated case disagrees with its own pair file
    (disks 2, 8: minor stress halved; 3, 9: axis rotated by 90 deg).  Its stresses are exactly
    those of the same file with the horizontal pairs 2-3, 4-5, 8-9 carrying no force -- i.e. it
    was produced from an earlier version of the input.  Membership agrees either way."""
    f = PEER / "fabricated"
    csv = str(f / "forceChains.csv")
    r = compare_with_fcf(str(f / "pair_test_1.txt"), str(f / "test_1.liggghts"), csv, 90.0)
    assert r["jaccard"] == 1.0
    bad = {k for k, v in r["rel_minor_stress"].items() if v > 2e-5} | {
        k for k, v in r["axis_1_minus_cos"].items() if v > 1e-5
    }
    assert bad == {2, 3, 8, 9}
    lines = (f / "pair_test_1.txt").read_text().splitlines(keepends=True)
    out = []
    for ln in lines:
        t = ln.split()
        if len(t) == 13 and (t[6], t[7]) in {("2", "3"), ("4", "5"), ("8", "9")}:
            t[9:12] = ["0", "0", "0"]
            ln = " ".join(t) + "\n"
        out.append(ln)
    p = tmp_path / "pair_old.txt"
    p.write_text("".join(out))
    r2 = compare_with_fcf(str(p), str(f / "test_1.liggghts"), csv, 90.0)
    assert r2["jaccard"] == 1.0
    assert r2["max_rel_minor_stress"] <= 2e-5 and r2["max_axis_1_minus_cos"] <= 1e-5


def test_vendored_peer_subset_is_small_and_licensed():
    """Reason: the vendored copy keeps its GPL-3.0 licence and names its source; no file over 2 MB, all under 1 MB."""
    files = [p for p in PEER.rglob("*") if p.is_file()]
    sizes = [p.stat().st_size for p in files]
    assert max(sizes) < 2 * 2**20 and sum(sizes) < 2**20, (max(sizes), sum(sizes))
    assert "GNU GENERAL PUBLIC LICENSE" in (PEER / "COPYING").read_text()[:200]
    readme = (PEER / "README.md").read_text()
    assert "Particles-Research/Force_Chain_Finder_Public" in readme and "2b92ae1" in readme

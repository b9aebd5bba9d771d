"""Flow diagnostics (postproc.flow.HopperFlow, an MDAnalysis AnalysisBase) and the pictures on a hand-made
hopper trajectory whose profile is computed by hand, and the picture of 5000 grains."""

import json
import math

import numpy as np
import pytest

from postproc import flow, pictures
from postproc.dumpwrite import format_snapshot
from postproc.geometry import Box

COLS = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"]
PAIRS = ["id_i", "id_j", "dx", "dy", "dz", "fnx", "fny", "fnz", "ftx", "fty", "ftz"]
BOX = Box(np.array([-20.0, -10.0, -0.5]), np.array([20.0, 30.0, 0.5]), periodic=np.array([False, True, True]))
DT = 0.001


def _hopper_run(tmp_path, n_frames=3):
    """Funnel: outlet y = 0, psi = 45, opening 10, wall tops y = 20; 5 d_p bins from h = -10.
    Per frame: 10 grains at h = 2.5 (v = (0, -2)), 4 at h = 7.5 (v = (3, 4)), 3 at h = -5 and 2 at h = -0.5
    (v_y = -6), 2 at h = 25; in the last frame one h = 2.5 grain sits at h = -5 instead."""
    grains = (
        [(2.5, 0.0, -2.0)] * 10
        + [(7.5, 3.0, 4.0)] * 4
        + [(-5.0, 0.0, 0.0)] * 3
        + [(-0.5, 0.0, -6.0)] * 2
        + [(25.0, 0.0, 0.0)] * 2
    )
    for f in range(n_frames):
        rows = []
        for k, (y, vx, vy) in enumerate(grains):
            if f == n_frames - 1 and k == 0:
                y, vx, vy = -5.0, 0.0, 0.0
            rows.append([k + 1, 1, -4.0 + 0.8 * (k % 10), y, 0.0, vx, vy, 0.0, 0.5])
        step = 1000 * f
        (tmp_path / f"atoms.{step}.dump").write_text(format_snapshot(step, BOX, COLS, np.array(rows)))
        pairs = np.array(
            [
                [1, 2, -0.8, 0, 0, 5, 0, 0, 0, 0, 0],
                [2, 3, -0.8, 0, 0, 5, 0, 0, 0, 0, 0],
                [1, 3, -1.6, 0, 0, 1, 1, 0, 0, 0, 0],
                [4, 5, -0.8, 0, 0, 0, 0, 0, 0, 0, 0],
            ],
            float,
        )
        (tmp_path / f"pairs.{step}.dump").write_text(format_snapshot(step, BOX, PAIRS, pairs, kind="entries"))
    geometry = {
        "outlet_y": 0.0,
        "wall_top_y": 20.0,
        "psi_deg": 45.0,
        "opening": 10.0,
        "calm_zone": [20.0, 23.0],
        "box_y": [-10.0, 30.0],
    }
    (tmp_path / "meta.json").write_text(
        json.dumps(
            {
                "engine": "lammps",
                "scene": "hopper",
                "deck_meta": {
                    "scene_geometry": geometry,
                    "pair_columns": PAIRS,
                    "dt": DT,
                    "shaking": {"amplitude": 0.0},
                },
            }
        )
    )
    return tmp_path


def test_hopper_flow_profile_by_hand(tmp_path):
    """Reason: bin [0, 5): funnel width 10 + 2 * 2.5 = 15, 10 disks of area pi/4 -> phi = 10 (pi/4) / 75; bin
    [5, 10): width 25, 4 disks -> pi / 125, speed 5; Z in [0, 5) = 6 loaded ends / 10 grains (the fn = 0 pair
    does not count); outflow = 2 * 6 / 2; funnel counts 14, 14, 13 -> slope -0.5 per unit time."""
    res = flow.run_flow(_hopper_run(tmp_path)).results
    assert res.edges[:4] == pytest.approx([-10, -5, 0, 5])
    phi0 = res.phi[0]
    assert phi0[2] == pytest.approx(10 * math.pi / 4 / 75, rel=1e-6)
    assert phi0[3] == pytest.approx(math.pi / 125, rel=1e-6)
    assert res.vy[0, 2] == pytest.approx(-2.0) and res.speed[0, 3] == pytest.approx(5.0)
    assert res.z[0, 2] == pytest.approx(0.6) and res.z[0, 3] == pytest.approx(0.0)
    assert list(res.n_funnel) == [14, 14, 13] and list(res.n_stream) == [5, 5, 6] and list(res.n_above) == [2, 2, 2]
    assert res.outflow == pytest.approx([6.0, 6.0, 6.0])
    assert res.times == pytest.approx([0.0, 1.0, 2.0])
    st = res.steadiness
    assert st["slope"] == pytest.approx(-0.5) and st["drift"] == pytest.approx(-0.5 * 2 / (41 / 3))
    assert st["steady"] is False
    assert list(res.pile_surface) == [0.0, 0.0, 0.0]  # phi 0.10 < 0.7 already in the lowest bin


def test_steadiness_of_a_flat_and_a_short_series():
    """Reason: a constant count has drift 0 (steady); two frames are too few to fit a trend (None)."""
    assert flow.steadiness([0, 1, 2, 3], [50, 50, 50, 50])["steady"] is True
    assert flow.steadiness([0, 1], [50, 40])["steady"] is None


def test_profile_and_scene_pictures_are_written(tmp_path):
    """Reason: both pictures of the hand-made run are PNGs; the profile table has one row per bin."""
    run = _hopper_run(tmp_path)
    f = flow.run_flow(run)
    pictures.profile_picture(f, json.loads((run / "meta.json").read_text()), tmp_path / "p.png")
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"
    assert len(pictures.profile_table(f)) == len(f.results.edges) - 1
    segs = pictures.wall_segments(json.loads((run / "meta.json").read_text()), 0)
    # inner faces from (+-5, 0) to (+-(5 + 20 / tan 45), 20)
    assert segs[0] == pytest.approx(np.array([[5.0, 0.0], [25.0, 20.0]]))


def test_5000_grains_draw_as_one_collection_each(tmp_path, monkeypatch):
    """Reason: 5000 grains and 10^4 chain contacts (synthetic_scene) are drawn as one EllipseCollection of 5000
    disks and one LineCollection of >= 10^4 segments, what keeps the picture at seconds (timed by
    benchmarks/picture_bench.py, no timed assert here)."""
    from matplotlib.collections import EllipseCollection, LineCollection

    sim, ana = pictures.synthetic_scene(tmp_path, n=5000)
    figures = []
    monkeypatch.setattr(pictures.plt, "close", lambda fig: figures.append(fig))
    drawn = pictures.scene_picture(sim, ana, tmp_path / "scene.png")
    assert drawn["grains"] == 5000 and drawn["chain_contacts"] == 10000
    cols = figures[0].axes[0].collections
    disks = [c for c in cols if isinstance(c, EllipseCollection)]
    lines = [c for c in cols if isinstance(c, LineCollection)]
    assert len(disks) == 1 and len(disks[0].get_offsets()) == 5000
    assert len(lines) == 1 and len(lines[0].get_segments()) >= 10000
    assert (tmp_path / "scene.png").read_bytes()[:4] == b"\x89PNG"

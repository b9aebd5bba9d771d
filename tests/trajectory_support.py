"""Shared checks of real engine dumps (used by test_decks_lammps.py and test_decks_liggghts.py): MDAnalysis'
LAMMPS dump reader against the project's reader, and corrupted copies of a run's pair dump."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from postproc import flow, readers, scene

F32 = float(np.finfo(np.float32).eps)


def assert_mdanalysis_reads_as_the_project_reader(run: Path) -> int:
    """Every atoms dump of ``run`` as one MDAnalysis trajectory: ids, positions (float32, relative to the box
    origin), velocities, radii (exact) and the box (edge vectors, incl. a Lees-Edwards tilt) equal the project
    reader's; returns the largest |tilt| seen."""
    from MDAnalysis.lib.mdamath import triclinic_vectors

    files = scene.run_dumps(run, "atoms")
    u = flow.universe(files)
    assert len(u.trajectory) == len(files) >= 2
    max_tilt = 0.0
    for ts, path in zip(u.trajectory, files):
        snap = next(readers.iter_snapshots(path))
        ids = snap.col("id").astype(np.int64)
        order = np.argsort(ids)
        assert ts.data["step"] == snap.timestep
        np.testing.assert_array_equal(u.atoms.ids, ids[order])
        pos = np.stack([snap.col(c) for c in ("x", "y", "z")], axis=1)[order]
        lo = np.asarray(snap.box.lo, float)
        scale = float(np.abs(pos).max() + np.abs(lo).max())
        np.testing.assert_allclose(ts.positions, pos - lo, rtol=0, atol=4 * F32 * scale)
        vel = np.stack([snap.col(c) for c in ("vx", "vy", "vz")], axis=1)[order]
        np.testing.assert_allclose(ts.velocities, vel, rtol=2 * F32, atol=2 * F32 * float(np.abs(vel).max()))
        np.testing.assert_array_equal(ts.data["radius"], snap.col("radius")[order])
        vectors = triclinic_vectors(ts.dimensions)  # rows a, b, c
        edge = float(snap.box.lengths.max())
        np.testing.assert_allclose(vectors, snap.box.h.T, rtol=0, atol=4 * F32 * edge)
        max_tilt = max(max_tilt, abs(snap.box.xy))
    return max_tilt


def corrupted_copy(run: Path, dest: Path, how: str) -> tuple[Path, tuple[int, int]]:
    """A copy of ``run`` whose last pair dump lost one contact (``how`` = 'missing') or gained a pair of two
    grains far apart (``how`` = 'apart'); returns the copy and the pair (id_i, id_j) concerned."""
    shutil.copytree(run, dest)
    pair_file = scene.run_dumps(dest, "pairs")[-1]
    names = scene.pair_names(scene.read_run_meta(dest))
    lines = pair_file.read_text().splitlines(keepends=True)
    head, rows = lines[:9], lines[9:]
    k_i, k_j = names.index("id_i"), names.index("id_j")
    if how == "missing":
        gone = rows.pop(0).split()
        pair = (int(float(gone[k_i])), int(float(gone[k_j])))
    elif how == "apart":
        atoms = next(readers.iter_snapshots(scene.run_dumps(dest, "atoms")[-1]))
        ids, x, y = atoms.col("id").astype(int), atoms.col("x"), atoms.col("y")
        a, b = int(np.argmin(x + y)), int(np.argmax(x + y))  # two far corners of the packing
        fields = rows[0].split()
        fields[k_i], fields[k_j] = str(ids[a]), str(ids[b])
        rows.append(" ".join(fields) + "\n")
        pair = (int(ids[a]), int(ids[b]))
    else:
        raise ValueError(how)
    head[3] = f"{len(rows)}\n"
    pair_file.write_text("".join(head + rows))
    return dest, pair

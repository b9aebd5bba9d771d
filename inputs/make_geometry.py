#!/usr/bin/env python3
"""Scene geometry for the LIGGGHTS decks: STL walls, box, and a random initial packing.

Called by the decks themselves (``shell ./make_geometry ...``: ``inputs/run.py`` puts that executable,
which runs this file with the launcher's own Python, into the run directory) inside the run's
scratch directory, so every STL, include and particle file lands in the run directory, never in
the repository.  Standard library only.

Sub-commands
------------
``hopper``  two inclined plane walls (the paper's hopper) as ASCII STL, plus ``geometry.in``
            (box and zone variables) and ``particles.in`` (``create_atoms`` lines: a random,
            non-overlapping, exactly equimolar packing inside the funnel, every grain then
            dropped straight down onto the one below or a wall, see :func:`settle_down`).
``shear``   ``geometry.in`` (initial and target box) and ``particles.in`` for a dilute random
            packing in a periodic square that the deck then compresses to the target ``phi``.

Arguments may come from a file, ``make_geometry.py hopper @geometry.args`` (the decks do
this: LIGGGHTS aborts on long input lines).  On bad input ``geometry.in`` holds a
``DECK_FAILED`` print and ``quit``, so the deck that includes it stops with the reason.

Coordinates (all in d_p): x horizontal, y vertical (gravity along -y), z normal to the
monolayer; every particle centre sits at z = 0.

Reading of psi (the paper's "wall inclination" / "outlet angle"): psi is the angle between each
hopper wall and the HORIZONTAL.  The two walls are mirror images about x = 0; each is a segment
of length ``wall_length`` rising from the outlet edge (x = +-opening/2, y = y_out) outwards to
(x = +-(opening/2 + L cos psi), y = y_out + L sin psi).  psi = 90 would be a vertical channel.

Outputs of ``hopper`` (file: content)
    hopper_left.stl, hopper_right.stl : one rectangle each (two triangles), spanning the slab
                                        z in [-slab/2, slab/2]
    geometry.in   : LIGGGHTS ``variable ... equal`` lines, names prefixed ``geo_``
    particles.in  : ``create_atoms T single x y 0`` lines, types 1..3 = the three diameters
"""

from __future__ import annotations

import argparse
import math
import os
import random
import re
import sys

#: diameters of the equimolar mixture, in d_p (types 1, 2, 3)
MIXTURE = (0.95, 1.0, 1.05)


# --------------------------------------------------------------------------------------------
# geometry
# --------------------------------------------------------------------------------------------
def hopper_walls(psi_deg: float, wall_length: float, opening: float, y_out: float):
    """End points of the two walls in the x-y plane.

    Returns ((x0, y0, x1, y1) left, (x0, y0, x1, y1) right), lower (outlet) end first, in d_p.
    """
    psi = math.radians(psi_deg)
    dx, dy = wall_length * math.cos(psi), wall_length * math.sin(psi)
    half = 0.5 * opening
    return (-half, y_out, -half - dx, y_out + dy), (half, y_out, half + dx, y_out + dy)


def funnel_half_width(y: float, psi_deg: float, opening: float, y_out: float) -> float:
    """Half-width (d_p) of the funnel at height y >= y_out (no upper cut)."""
    return 0.5 * opening + (y - y_out) / math.tan(math.radians(psi_deg))


def stl_rectangle(name: str, p0, p1, half_thickness: float) -> str:
    """ASCII STL of the rectangle swept by segment p0-p1 (x-y plane) over z in +-half_thickness."""
    (x0, y0), (x1, y1) = p0, p1
    a, b = (x0, y0, -half_thickness), (x1, y1, -half_thickness)
    c, d = (x1, y1, half_thickness), (x0, y0, half_thickness)
    tx, ty = x1 - x0, y1 - y0
    norm = math.hypot(tx, ty)
    n = (-ty / norm, tx / norm, 0.0)  # in-plane normal; LIGGGHTS walls are two-sided
    lines = [f"solid {name}"]
    for tri in ((a, b, c), (a, c, d)):
        lines.append(f"  facet normal {n[0]:.12e} {n[1]:.12e} {n[2]:.12e}")
        lines.append("    outer loop")
        lines += [f"      vertex {v[0]:.12e} {v[1]:.12e} {v[2]:.12e}" for v in tri]
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append(f"endsolid {name}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# random packing (random sequential addition on a hash grid; stdlib only)
# --------------------------------------------------------------------------------------------
def equimolar_types(n: int, rng: random.Random) -> list[int]:
    """n atom types 1..3, counts differing by at most one (exactly equimolar by number), shuffled."""
    types = [1 + (i % 3) for i in range(n)]
    rng.shuffle(types)
    return types


def random_packing(types, inside, bbox, rng: random.Random, gap: float = 0.005, max_tries: int = 4000, periodic=None):
    """Place disks of diameters MIXTURE[type-1] without overlap (clearance ``gap``).

    inside(x, y, r) -> bool accepts a centre; bbox = (xlo, xhi, ylo, yhi) bounds the trial points;
    periodic = (Lx, Ly) wraps distances (minimum image) for a periodic box.  Largest disks are
    placed first (easier), the list is then returned in the shuffled type order.
    Returns a list of (type, x, y); raises RuntimeError when a disk cannot be placed.
    """
    xlo, xhi, ylo, yhi = bbox
    cell = max(MIXTURE) + gap
    grid: dict[tuple[int, int], list[tuple[float, float, float]]] = {}
    ncx = max(1, int((xhi - xlo) / cell)) if periodic else None
    ncy = max(1, int((yhi - ylo) / cell)) if periodic else None
    if periodic:
        cell_x, cell_y = (xhi - xlo) / ncx, (yhi - ylo) / ncy
    else:
        cell_x = cell_y = cell
    order = sorted(range(len(types)), key=lambda i: -MIXTURE[types[i] - 1])
    placed: dict[int, tuple[float, float]] = {}
    for i in order:
        r = 0.5 * MIXTURE[types[i] - 1]
        for _ in range(max_tries):
            x, y = rng.uniform(xlo, xhi), rng.uniform(ylo, yhi)
            if not inside(x, y, r):
                continue
            cx, cy = int((x - xlo) // cell_x), int((y - ylo) // cell_y)
            ok = True
            for ix in (cx - 1, cx, cx + 1):
                for iy in (cy - 1, cy, cy + 1):
                    key = (ix % ncx, iy % ncy) if periodic else (ix, iy)
                    for ox, oy, orad in grid.get(key, ()):
                        ddx, ddy = x - ox, y - oy
                        if periodic:
                            ddx -= periodic[0] * round(ddx / periodic[0])
                            ddy -= periodic[1] * round(ddy / periodic[1])
                        if ddx * ddx + ddy * ddy < (r + orad + gap) ** 2:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if ok:
                key = (cx % ncx, cy % ncy) if periodic else (cx, cy)
                grid.setdefault(key, []).append((x, y, r))
                placed[i] = (x, y)
                break
        else:
            raise RuntimeError(
                f"could not place particle {len(placed) + 1} of {len(types)} "
                f"after {max_tries} tries: region too small for this fill fraction"
            )
    return [(types[i], *placed[i]) for i in range(len(types))]


def settle_down(particles, floor_y, gap: float):
    """Drop every disk straight down (lowest first) until it rests, with clearance ``gap``, on a
    disk already dropped or on the floor ``floor_y(x, r) -> lowest allowed centre height``.

    A crude deposition (no rolling): it turns the loose random packing into a stack in which
    every disk is (nearly) supported, so the engine starts from contacts instead of a long free
    fall, and the box need not be taller than the settled pile.  particles: [(type, x, y)].
    """
    order = sorted(range(len(particles)), key=lambda i: particles[i][2])
    width = 2.0 * max(MIXTURE) * 0.5 + gap
    columns: dict[int, list[tuple[float, float, float]]] = {}
    out = list(particles)
    for i in order:
        t, x, y = particles[i]
        r = 0.5 * MIXTURE[t - 1]
        land = floor_y(x, r)
        key = int(math.floor(x / width))
        for k in (key - 1, key, key + 1):
            for ox, oy, orad in columns.get(k, ()):
                reach = r + orad + gap
                dx = x - ox
                if abs(dx) < reach and oy < y + 1e-12:
                    land = max(land, oy + math.sqrt(reach * reach - dx * dx))
        y_new = min(y, land) if land <= y else y  # never move a disk up
        columns.setdefault(key, []).append((x, y_new, r))
        out[i] = (t, x, y_new)
    return out


def write_atomic(path: str, text: str) -> None:
    """Write text to path via a temporary name (a crash never leaves a half-written file)."""
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


def variables_block(values: dict[str, float]) -> str:
    return "".join(f"variable {k} equal {v:.12g}\n" for k, v in values.items())


def particles_block(particles) -> str:
    """create_atoms lines; x y rounded to 1e-9 d_p (exact enough, files stay small)."""
    return "".join(f"create_atoms {t} single {x:.9f} {y:.9f} 0.0 units box\n" for t, x, y in particles)


def mean_disk_area() -> float:
    return sum(math.pi * d * d / 4.0 for d in MIXTURE) / len(MIXTURE)


# --------------------------------------------------------------------------------------------
# scenes
# --------------------------------------------------------------------------------------------
def make_hopper(a) -> dict[str, float]:
    if not 0.0 < a.psi < 90.0:
        raise ValueError(f"--psi must be in (0, 90) degrees (angle of the walls to the horizontal), got {a.psi}")
    if a.wall_length <= 0 or a.opening <= 2 * max(MIXTURE):
        raise ValueError(
            f"--wall-length must be > 0 and --opening > {2 * max(MIXTURE)} d_p (got {a.wall_length}, {a.opening})"
        )
    if a.drop_height < a.amplitude + 2.0 or a.head_height < a.amplitude + 2.0:
        raise ValueError(
            f"--drop-height ({a.drop_height}) and --head-height ({a.head_height}) must exceed "
            f"the shaking amplitude ({a.amplitude}) by >= 2 d_p so the walls stay in the box"
        )
    if not 0.05 <= a.fill_phi <= 0.5:
        raise ValueError(f"--fill-phi must be in [0.05, 0.5] (random sequential addition), got {a.fill_phi}")
    y_out = a.drop_height
    left, right = hopper_walls(a.psi, a.wall_length, a.opening, y_out)
    half_top = right[2]
    y_top = right[3]
    h_walls = y_top - y_out
    # fill level: funnel area opening*h + h^2/tan(psi) up to the wall top, then a column 2*half_top wide
    need = a.natoms * mean_disk_area() / a.fill_phi
    cot = 1.0 / math.tan(math.radians(a.psi))
    funnel_area = a.opening * h_walls + h_walls**2 * cot
    if need <= funnel_area:
        h_fill = (-a.opening + math.sqrt(a.opening**2 + 4.0 * cot * need)) / (2.0 * cot)
    else:
        h_fill = h_walls + (need - funnel_area) / (2.0 * half_top)
    y_fill = y_out + h_fill
    ylo = 0.0
    yhi = max(y_top, y_fill) + a.head_height
    xlo, xhi = -half_top - 0.5, half_top + 0.5  # side walls sit at +-half_top
    half_slab = 0.5 * a.slab
    for name, w in (("hopper_left", left), ("hopper_right", right)):
        write_atomic(
            os.path.join(a.out, f"{name}.stl"), stl_rectangle(name, (w[0], w[1]), (w[2], w[3]), 0.9 * half_slab)
        )
    rng = random.Random(a.seed)
    types = equimolar_types(a.natoms, rng)
    margin = a.gap

    def inside(x, y, r):
        if y < y_out + 2 * r or y > y_fill:
            return False
        half = min(funnel_half_width(y, a.psi, a.opening, y_out), half_top)
        # distance to an inclined wall: (half - |x|) * sin(psi) in the funnel part
        if y <= y_top:
            return (half - abs(x)) * math.sin(math.radians(a.psi)) > r + margin
        return half_top - abs(x) > r + margin

    particles = random_packing(types, inside, (-half_top, half_top, y_out, y_fill), rng, gap=a.gap)
    if a.settle:
        tan_psi, cos_psi = math.tan(math.radians(a.psi)), math.cos(math.radians(a.psi))

        def floor_y(x, r):
            """Lowest centre height at abscissa x: on a wall, on an outlet edge, or on a virtual
            floor across the opening (grains there start just above the outlet and then fall)."""
            reach = r + a.gap
            d_edge = abs(x) - 0.5 * a.opening
            y = y_out + reach  # virtual floor at the outlet
            if d_edge > -reach / math.sin(math.radians(a.psi)):
                # clear of the wall's plane, even where it is extended below the outlet edge
                # (grains just inside the opening were kicked out by the engine otherwise)
                y = max(y, y_out + d_edge * tan_psi + reach / cos_psi)
            return y

        particles = settle_down(particles, floor_y, a.gap)
        y_fill = max(p[2] + 0.5 * MIXTURE[p[0] - 1] for p in particles)
        yhi = max(y_top, y_fill) + a.head_height
    write_atomic(os.path.join(a.out, "particles.in"), particles_block(particles))
    geo = {
        "geo_xlo": xlo,
        "geo_xhi": xhi,
        "geo_ylo": ylo,
        "geo_yhi": yhi,
        "geo_zlo": -half_slab,
        "geo_zhi": half_slab,
        "geo_half_top": half_top,
        "geo_y_out": y_out,
        "geo_y_top": y_top,
        "geo_y_fill": y_fill,
        "geo_natoms": float(a.natoms),
    }
    write_atomic(os.path.join(a.out, "geometry.in"), variables_block(geo))
    return geo


def make_shear(a) -> dict[str, float]:
    if not 0.3 < a.phi < 0.95:
        raise ValueError(f"--phi must be in (0.3, 0.95), got {a.phi}")
    if not 0.05 <= a.fill_phi <= 0.5 or a.fill_phi >= a.phi:
        raise ValueError(f"--fill-phi must be in [0.05, 0.5] and below --phi, got {a.fill_phi}")
    rng = random.Random(a.seed)
    types = equimolar_types(a.natoms, rng)
    solid = sum(math.pi * MIXTURE[t - 1] ** 2 / 4.0 for t in types)  # exact, from the real types
    side0 = math.sqrt(solid / a.fill_phi)
    side = math.sqrt(solid / a.phi)
    half0 = 0.5 * side0
    particles = random_packing(
        types, lambda x, y, r: True, (-half0, half0, -half0, half0), rng, gap=a.gap, periodic=(side0, side0)
    )
    # wrap into [-half0, half0)
    particles = [(t, (x + half0) % side0 - half0, (y + half0) % side0 - half0) for t, x, y in particles]
    write_atomic(os.path.join(a.out, "particles.in"), particles_block(particles))
    geo = {
        "geo_half0": half0,
        "geo_half": 0.5 * side,
        "geo_zlo": -0.5 * a.slab,
        "geo_zhi": 0.5 * a.slab,
        "geo_solid_area": solid,
        "geo_natoms": float(a.natoms),
    }
    write_atomic(os.path.join(a.out, "geometry.in"), variables_block(geo))
    return geo


def main(argv=None) -> int:
    global MIXTURE
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], fromfile_prefix_chars="@")
    ap.convert_arg_line_to_args = lambda line: line.split()
    sub = ap.add_subparsers(dest="scene", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--natoms", type=int, required=True, help="number of particles")
    common.add_argument("--seed", type=int, default=1, help="RNG seed of the packing")
    common.add_argument("--slab", type=float, default=1.2, help="slab (box) thickness in z [d_p]")
    common.add_argument("--fill-phi", type=float, default=0.45, help="area fraction of the initial packing")
    common.add_argument(
        "--diameters", type=float, nargs=3, default=list(MIXTURE), help="diameters of types 1, 2, 3 [d_p]"
    )
    common.add_argument(
        "--gap", type=float, default=0.005, help="smallest surface gap between particles (and to walls) [d_p]"
    )
    common.add_argument("--out", default=".", help="output directory (the run's working directory)")
    h = sub.add_parser("hopper", parents=[common], help="hopper walls + packing")
    h.add_argument("--psi", type=float, required=True, help="wall angle to the horizontal [deg]")
    h.add_argument("--wall-length", type=float, default=90.0, help="wall (edge) length [d_p]")
    h.add_argument("--opening", type=float, default=30.0, help="outlet width [d_p]")
    h.add_argument("--drop-height", type=float, default=20.0, help="free space below the outlet [d_p]")
    h.add_argument("--head-height", type=float, default=12.0, help="free space above the fill [d_p]")
    h.add_argument("--amplitude", type=float, default=0.0, help="shaking amplitude (room kept) [d_p]")
    h.add_argument("--settle", type=int, default=1, help="1: drop the packing down onto walls/grains")
    s = sub.add_parser("shear", parents=[common], help="periodic packing for simple shear")
    s.add_argument("--phi", type=float, default=0.82, help="target area fraction")
    a = ap.parse_args(argv)
    MIXTURE = tuple(a.diameters)
    if min(MIXTURE) <= 0:
        ap.error(f"--diameters must be positive, got {MIXTURE}")
    if a.natoms < 2:
        ap.error(f"--natoms must be >= 2, got {a.natoms}")
    try:
        geo = make_hopper(a) if a.scene == "hopper" else make_shear(a)
    except (ValueError, RuntimeError) as exc:
        print(f"make_geometry.py: {exc}", file=sys.stderr)
        # the deck includes geometry.in next: make it report the failure and stop
        reason = re.sub(r"[^A-Za-z0-9 .,:;=()+\-_/]", " ", str(exc))
        write_atomic(
            os.path.join(a.out, "geometry.in"), f'print "DECK_FAILED: make_geometry.py {a.scene}: {reason}"\nquit\n'
        )
        return 1
    print("make_geometry.py: " + " ".join(f"{k}={v:.6g}" for k, v in geo.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())

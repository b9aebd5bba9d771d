#!/usr/bin/env python3
"""Speed of the DEM decks: particle-steps per second per scene, engine and MPI rank count,
side by side with a bare dense packing of the same N in the same engine, and the cost of
output (the same deck with and without dumps).

    .venv/bin/python benchmarks/deck_bench.py [--n 1000] [--steps 6000] [--ranks 1 2]
        [--engines lammps liggghts] [--scenes hopper shaken shear] [--dump-every 1000]

Every scene that has a deck (inputs/<engine>/in.<scene>) is run through inputs/run.py;
rates come from the engine's last "Loop time of T on P procs for S steps with N atoms"
line (the production run), rate = N*S/T.  Outputs go to benchmarks/out/ (git-ignored).

Columns: rate [particle-steps/s], vs_bare = rate / bare-packing rate (goal >= 0.70),
out_cost = 1 - rate(dumps every --dump-every) / rate(no dumps) (goal <= 0.10), and
out_cost@paper = the same cost per snapshot scaled to dump_every = 20000 (config.yaml).
Paper scale: hours = steps_total * 5000 / rate(N=5000 if run with --n 5000).
"""
from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "inputs"))
from run import DeckError, run_deck  # noqa: E402

OUT = ROOT / "benchmarks" / "out" / "deck_bench"
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
# config.yaml name -> alternative deck variable names (an engine's decks may use either)
ALIASES = {"n_particles": ("n_particles", "natoms"),
           "steps_transient": ("steps_transient", "ntransient"),
           "steps_sample": ("steps_sample", "nsteps"),
           "dump_every": ("dump_every",)}
PAPER_DUMP_EVERY = 20000
PAPER_STEPS = {"hopper": 800000, "shaken": 800000, "shear": 4000000}  # transient + sample


def deck_names(engine: str) -> dict[str, str]:
    """Map config names to the variable names an engine's decks actually declare."""
    text = "\n".join(p.read_text(errors="replace") for p in (ROOT / "inputs" / engine).glob("*")
                     if p.is_file())
    names = {}
    for key, options in ALIASES.items():
        names[key] = next((o for o in options if re.search(rf"^variable\s+{o}\s+index", text, re.M)),
                          options[0])
    names["declared"] = set(re.findall(r"^variable\s+(\w+)\s+index", text, re.M))
    return names


def loop_rate(log: Path, sample_steps: int = 0) -> tuple[float, int]:
    """(particle-steps/s, ranks) over the trailing runs of an engine log that cover
    `sample_steps` (a deck may run its sampling phase as one run or in chunks)."""
    hits = LOOP.findall(log.read_text(errors="replace"))
    if not hits:
        raise DeckError(f"no 'Loop time' line in {log}")
    seconds = work = steps_seen = 0.0
    for t, procs, steps, atoms in reversed(hits):
        seconds += float(t)
        work += int(atoms) * int(steps)
        steps_seen += int(steps)
        if steps_seen >= sample_steps:
            break
    return work / seconds, int(hits[-1][1])


def hex_packing(n: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Dense hex packing (spacing 1.0 d_p) of about n sites in a periodic box: positions
    (n, 2), equimolar types (n,), box lengths Lx, Ly."""
    nx = max(2, int(round(np.sqrt(n / (np.sqrt(3) / 2)) / 2)) * 2)
    ny = max(2, int(np.ceil(n / nx / 2)) * 2)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    x = (i + 0.5 * (j % 2)).ravel().astype(float)
    y = (j * np.sqrt(3) / 2).ravel()
    pos = np.c_[x, y][:n]
    types = np.random.default_rng(seed).permutation(np.arange(n) % 3 + 1)
    return pos, types, float(nx), float(ny * np.sqrt(3) / 2)


BARE_LAMMPS = """# bare dense packing (benchmark reference): same contact model, no walls/fixes/output
include ${{inputs_dir}}/common/physics.in
include ${{inputs_dir}}/lammps/mixture.in
dimension 2
units lj
atom_style sphere
boundary p p p
processors * * 1
region box block -0.25 {lx} -0.25 {ly} -0.5 0.5
create_box 3 box
include atoms.in
include ${{inputs_dir}}/lammps/contact.in
velocity all create 1.0e-4 1 dist gaussian
fix planar all enforce2d
thermo 1000
run {steps}
print "DECK_DONE"
"""

BARE_LIGGGHTS = """# bare dense packing (benchmark reference), quasi-2D monolayer, LIGGGHTS
include ${{inputs_dir}}/common/physics.in
include ${{inputs_dir}}/liggghts/engine.in
boundary p p f
region box block -0.25 {lx} -0.25 {ly} -0.6 0.6 units box
create_box 3 box
neighbor 0.1 bin
neigh_modify delay 0
include ${{inputs_dir}}/liggghts/contact.in
include atoms.in
set type 1 diameter 0.95
set type 2 diameter 1.0
set type 3 diameter 1.05
set group all density ${{rho}}
fix integr all nve/sphere
fix flat all setforce NULL NULL 0.0
thermo 1000
run {steps}
print "DECK_DONE"
"""


def bare_deck(engine: str, n: int, steps: int, where: Path) -> Path:
    """Write the bare-packing deck and its atoms include; return the deck path."""
    where.mkdir(parents=True, exist_ok=True)
    pos, types, lx, ly = hex_packing(n)
    extra = "" if engine == "lammps" else " units box"
    (where / "atoms.in").write_text("".join(f"create_atoms {t} single {x:.6f} {y:.6f} 0.0{extra}\n"
                                            for (x, y), t in zip(pos, types)))
    template = BARE_LAMMPS if engine == "lammps" else BARE_LIGGGHTS
    deck = where / f"in.bare_{engine}"
    deck.write_text(template.format(lx=lx - 0.25, ly=ly - 0.25, steps=steps))
    return deck


def run_bare(engine: str, n: int, steps: int, ranks: int) -> float:
    """Rate of the bare packing (runs in its own directory so `include atoms.in` resolves)."""
    where = OUT / f"bare_{engine}_n{n}"
    deck = bare_deck(engine, n, steps, where)
    out = OUT / f"bare_{engine}_n{n}_np{ranks}"
    # run.py runs in a scratch dir: point the include at the absolute atoms file
    deck.write_text(deck.read_text().replace("include atoms.in", f"include {where / 'atoms.in'}"))
    run_deck(engine, "bare", out, {}, ntasks=ranks, deck=deck, quiet=True)
    return loop_rate(out / "log.engine", steps)[0]


def run_scene(engine: str, scene: str, n: int, steps: int, ranks: int, dump_every: int) -> float:
    names = deck_names(engine)
    transient = steps // 3
    variables = {names["n_particles"]: n, names["steps_transient"]: transient,
                 names["steps_sample"]: steps - transient,
                 names["dump_every"]: dump_every if dump_every > 0 else 10 ** 9}
    # preparation stages (settling pour, compression), when a deck has them: keep them short
    for name, value in (("steps_fill", transient), ("nfill", transient),
                        ("steps_compress", 20000), ("steps_relax", 2000)):
        if name in names["declared"]:
            variables[name] = value
    tag = f"{engine}_{scene}_n{n}_np{ranks}_d{dump_every}"
    run_deck(engine, scene, OUT / tag, variables, ntasks=ranks, quiet=True)
    return loop_rate(OUT / tag / "log.engine", steps - transient)[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1000, help="particles per scene")
    ap.add_argument("--steps", type=int, default=6000, help="steps per timed run (1/3 transient)")
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--engines", nargs="+", default=["lammps", "liggghts"])
    ap.add_argument("--scenes", nargs="+", default=["hopper", "shaken", "shear"])
    ap.add_argument("--dump-every", type=int, default=1000, help="dump interval of the 'with output' run")
    args = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    rows = []
    t0 = time.time()
    for engine in args.engines:
        scenes = [s for s in args.scenes if (ROOT / "inputs" / engine / f"in.{s}").is_file()]
        if not scenes:
            print(f"# {engine}: no decks, skipped")
            continue
        for ranks in args.ranks:
            try:
                bare = run_bare(engine, args.n, args.steps, ranks)
            except DeckError as exc:
                print(f"# {engine} bare packing failed: {exc}")
                bare = float("nan")
            rows.append((engine, "bare", ranks, bare, 1.0, float("nan"), float("nan"), float("nan")))
            for scene in scenes:
                try:
                    quiet_rate = run_scene(engine, scene, args.n, args.steps, ranks, 0)
                    dump_rate = run_scene(engine, scene, args.n, args.steps, ranks, args.dump_every)
                except DeckError as exc:
                    print(f"# {engine} {scene} np{ranks} failed: {exc}")
                    continue
                cost = 1.0 - dump_rate / quiet_rate
                cost_paper = cost * args.dump_every / PAPER_DUMP_EVERY
                hours = PAPER_STEPS[scene] * 5000 / quiet_rate / 3600.0
                rows.append((engine, scene, ranks, quiet_rate, quiet_rate / bare, cost, cost_paper, hours))
    print(f"\n# N = {args.n}, {args.steps} steps per run, dumps every {args.dump_every} steps "
          f"in the 'with output' run; wall time {time.time() - t0:.0f} s")
    print(f"{'engine':9s} {'scene':7s} {'np':>2s} {'rate[p-steps/s]':>16s} {'vs_bare':>8s} "
          f"{'out_cost':>9s} {'out@20000':>9s} {'paper_h*':>9s}")
    for engine, scene, ranks, rate, ratio, cost, cost_paper, hours in rows:
        print(f"{engine:9s} {scene:7s} {ranks:2d} {rate:16.4g} {ratio:8.2f} {cost:9.1%} "
              f"{cost_paper:9.2%} {hours:9.2f}")
    print("# paper_h*: hours for the paper-scale run (N=5000; hopper/shaken 8e5 steps, shear 4e6 "
          "steps) at this run's rate -- meaningful when --n 5000")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Speed of the DEM decks: particle-steps per CPU second per scene, engine and MPI rank count,
side by side with a bare dense packing of the same N in the same engine, and the cost of
output (the same deck with and without dumps).

    .venv/bin/python benchmarks/deck_bench.py [--n 1000] [--steps 6000] [--ranks 1 2]
        [--engines lammps liggghts] [--scenes hopper shaken shear] [--dump-every 1000]
        [--transient STEPS] [--fill STEPS] [--repeat K] [--var NAME VALUE ...]

Every scene that has a deck (inputs/<engine>/in.<scene>) is run through inputs/run.py.
Rates are CPU rates, measured by difference: each configuration runs twice, with S and 2S
production steps (S = --steps minus the transient) and otherwise identical, and
rate = N * S / (CPU(2S run) - CPU(S run)), CPU = user + system time of the engine
processes (all ranks).  The difference removes start-up, seeding and fill, and CPU time
does not grow when other jobs share the cores (the engines' "Loop time" is wall time: on a
loaded machine it measures the load).  Outputs go to benchmarks/out/ (git-ignored).

The bare packing has the same N, contact model, timestep and neighbour settings (skin
0.2 d_p in LIGGGHTS, as the hopper decks; the LAMMPS decks' skin) and nothing else: no
walls, gravity, fixes, checks or output.  It is a hexagonal packing of spacing 1 d_p in a
periodic box (pairs with a 1.05 d_p grain start overlapped by up to 0.05 d_p, so it rings
and every grain keeps up to six contacts), denser than a hopper pile: per grain it has more
contacts (column neigh = the engine's neighbours per atom: ~3.1 against 1.7-2.4 for the
LIGGGHTS hoppers at N = 1000), so vs_bare flatters a scene.

Columns: rate [particle-steps per CPU second], vs_bare = rate / bare-packing rate (goal
>= 0.70), neigh = neighbours per atom at the end, out_cost = 1 - rate(dumps every
--dump-every) / rate(no dumps) (goal <= 0.10), out@20000 = the same cost per snapshot
scaled to dump_every = 20000 (config.yaml), paper_h* = CPU hours of the paper-scale run.
"""

from __future__ import annotations

import argparse
import re
import resource
import sys
import time
from pathlib import Path

import numpy as np

from inputs import deckvars
from inputs.run import DeckError, run_deck

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "out" / "deck_bench"
NEIGHS = re.compile(r"Ave neighs/atom = ([0-9.eE+-]+)")
PAPER_DUMP_EVERY = 20000
PAPER_STEPS = {"hopper": 800000, "shaken": 800000, "shear": 4000000}  # transient + sample


def declared(engine: str, scene: str) -> set[str]:
    """The variables ``inputs/<engine>/in.<scene>`` declares (with its includes)."""
    return set(deckvars.declared(ROOT / "inputs" / engine / f"in.{scene}", ROOT / "inputs"))


def child_cpu() -> float:
    """User + system CPU seconds of all finished child processes so far (engines, mpirun ranks)."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed(fn, *args, **kwargs) -> float:
    """CPU seconds the child processes of one call used."""
    c0 = child_cpu()
    fn(*args, **kwargs)
    return child_cpu() - c0


def neighbours(log: Path) -> float:
    """Neighbours per atom of the engine's last run (nan if not reported)."""
    hits = NEIGHS.findall(log.read_text(errors="replace"))
    return float(hits[-1]) if hits else float("nan")


def median(rates: list[float]) -> float:
    """Median of the finite rates (nan if none)."""
    good = [r for r in rates if np.isfinite(r)]
    return float(np.median(good)) if good else float("nan")


def cpu_rate(n: int, steps: int, cpu_short: float, cpu_long: float) -> float:
    """particle-steps per CPU second from two runs that differ by `steps` production steps."""
    extra = cpu_long - cpu_short
    return n * steps / extra if extra > 0 else float("nan")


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
neighbor 0.2 bin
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
    (where / "atoms.in").write_text(
        "".join(f"create_atoms {t} single {x:.6f} {y:.6f} 0.0{extra}\n" for (x, y), t in zip(pos, types))
    )
    template = BARE_LAMMPS if engine == "lammps" else BARE_LIGGGHTS
    deck = where / f"in.bare_{engine}"
    deck.write_text(template.format(lx=lx - 0.25, ly=ly - 0.25, steps=steps))
    return deck


def run_bare(engine: str, n: int, steps: int, ranks: int, repeat: int = 1) -> tuple[float, float]:
    """(CPU rate, neighbours per atom) of the bare packing: `repeat` pairs of runs of `steps` and
    2 `steps` steps (each in its own directory so `include atoms.in` resolves); median rate."""
    rates = []
    for _ in range(repeat):
        cpu = []
        for k in (1, 2):
            where = OUT / f"bare_{engine}_n{n}_s{k * steps}"
            deck = bare_deck(engine, n, k * steps, where)
            out = OUT / f"bare_{engine}_n{n}_np{ranks}_s{k * steps}"
            # run.py runs in a scratch dir: point the include at the absolute atoms file
            deck.write_text(deck.read_text().replace("include atoms.in", f"include {where / 'atoms.in'}"))
            cpu.append(timed(run_deck, engine, "bare", out, {}, ntasks=ranks, deck=deck, quiet=True))
        rates.append(cpu_rate(n, steps, *cpu))
    return median(rates), neighbours(out / "log.engine")


def run_scene(
    engine: str,
    scene: str,
    n: int,
    steps: int,
    ranks: int,
    dump_every: int,
    transient: int,
    fill: int,
    extra: dict[str, str] | None = None,
    repeat: int = 1,
) -> tuple[float, float]:
    """(CPU rate, neighbours per atom) of one scene: `repeat` pairs of runs with steps - transient
    and twice as many sampled steps, otherwise identical (same seed, fill and transient); median."""
    names = declared(engine, scene)
    sample = steps - transient
    rates = []
    for k in [1, 2] * repeat:
        if k == 1:
            cpu = []
        variables = {
            "n_particles": n,
            "steps_transient": transient,
            "steps_sample": k * sample,
            "dump_every": dump_every if dump_every > 0 else 10**9,
        }
        # preparation stages (settling pour, compression), when a deck has them: keep them short
        for name, value in (("steps_fill", fill), ("steps_compress", 20000), ("steps_relax", 2000)):
            if name in names:
                variables[name] = value
        variables.update({k_: v_ for k_, v_ in (extra or {}).items() if k_ in names})
        tag = f"{engine}_{scene}_n{n}_np{ranks}_d{dump_every}_s{k * sample}"
        cpu.append(timed(run_deck, engine, scene, OUT / tag, variables, ntasks=ranks, quiet=True))
        if k == 2:
            rates.append(cpu_rate(n, sample, *cpu))
    return median(rates), neighbours(OUT / tag / "log.engine")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1000, help="particles per scene")
    ap.add_argument("--steps", type=int, default=6000, help="transient + sampled steps of the shorter run of each pair")
    ap.add_argument("--transient", type=int, default=None, help="transient steps (default: steps/3)")
    ap.add_argument(
        "--fill", type=int, default=None, help="settling steps of decks with a fill stage (default: the transient)"
    )
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--engines", nargs="+", default=["lammps", "liggghts"])
    ap.add_argument("--scenes", nargs="+", default=["hopper", "shaken", "shear"])
    ap.add_argument("--dump-every", type=int, default=1000, help="dump interval of the 'with output' run")
    ap.add_argument(
        "--repeat",
        type=int,
        default=1,
        help="pairs of runs per configuration (median rate; CPU time is noisy on shared cores)",
    )
    ap.add_argument(
        "--var",
        nargs=2,
        action="append",
        default=[],
        metavar=("NAME", "VALUE"),
        help="scene deck variable (e.g. --var wall_length 40.2), passed where a deck declares it",
    )
    args = ap.parse_args(argv)
    extra = dict(args.var)
    transient = args.steps // 3 if args.transient is None else args.transient
    fill = transient if args.fill is None else args.fill
    sample = args.steps - transient
    if sample <= 0:
        ap.error("--steps must exceed --transient")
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
                bare, bare_nb = run_bare(engine, args.n, sample, ranks, args.repeat)
            except DeckError as exc:
                print(f"# {engine} bare packing failed: {exc}")
                bare, bare_nb = float("nan"), float("nan")
            rows.append((engine, "bare", ranks, bare, 1.0, bare_nb, float("nan"), float("nan"), float("nan")))
            for scene in scenes:
                try:
                    quiet_rate, nb = run_scene(
                        engine, scene, args.n, args.steps, ranks, 0, transient, fill, extra, args.repeat
                    )
                    dump_rate, _ = run_scene(
                        engine, scene, args.n, args.steps, ranks, args.dump_every, transient, fill, extra, args.repeat
                    )
                except DeckError as exc:
                    print(f"# {engine} {scene} np{ranks} failed: {exc}")
                    continue
                cost = 1.0 - dump_rate / quiet_rate
                cost_paper = cost * args.dump_every / PAPER_DUMP_EVERY
                hours = PAPER_STEPS[scene] * 5000 / quiet_rate / 3600.0
                rows.append((engine, scene, ranks, quiet_rate, quiet_rate / bare, nb, cost, cost_paper, hours))
    print(
        f"\n# N = {args.n}; {args.repeat} pair(s) of runs of {transient} + {sample} and {transient} + {2 * sample} steps "
        f"(fill {fill} where a deck has one), dumps every {args.dump_every} steps in the "
        f"'with output' runs; {' '.join(f'{k}={v}' for k, v in extra.items()) or 'deck geometry'}; "
        f"wall time {time.time() - t0:.0f} s"
    )
    print(
        f"{'engine':9s} {'scene':7s} {'np':>2s} {'rate[p-steps/cpu-s]':>19s} {'vs_bare':>8s} {'neigh':>6s} "
        f"{'out_cost':>9s} {'out@20000':>9s} {'paper_h*':>9s}"
    )
    for engine, scene, ranks, rate, ratio, nb, cost, cost_paper, hours in rows:
        print(
            f"{engine:9s} {scene:7s} {ranks:2d} {rate:19.4g} {ratio:8.2f} {nb:6.2f} {cost:9.1%} "
            f"{cost_paper:9.2%} {hours:9.2f}"
        )
    print(
        "# paper_h*: CPU hours (all ranks) of the paper-scale run (N=5000; hopper/shaken 8e5 steps, "
        "shear 4e6 steps) at this rate -- meaningful when --n 5000"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

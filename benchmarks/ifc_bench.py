"""Speed vs accuracy of the IFC pair statistics.

For grid steps 2, 1, 0.5 (and 0.25 unless --no-quarter) deg, cell-centred sampling, prints per
constraint set the CPU seconds of the exact method, the FFT approximation and the 4D brute force,
the brute/exact ratio, the peak memory of each run, and the accuracy of p(delta), p(alpha)
against the finest grid (total variation on 1 deg bins).  The brute force is run in full where it
takes less than --brute-budget CPU seconds (estimated); otherwise on a random subset of P1
configurations and extrapolated linearly in the number of P1 configurations (marked '~').  A Monte
Carlo sampler of (P1, P2) pairs (rejection sampling of continuous angles) is the alternative a user
might pick; its error vs CPU time is measured too.  Writes benchmarks/out/ifc_bench.json and
benchmarks/out/ifc_speed_accuracy.png.

Each measurement runs in a fresh subprocess (one core: OMP/BLAS threads = 1) so peak RSS is
per run.  Usage:  .venv/bin/python benchmarks/ifc_bench.py [--no-quarter] [--quick]
                [--ab OLD_ROOT [--repeats 3]]   (side by side with an older `ifc` copy)
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "out"
SETS = ("none", "angles", "forces", "both")


def _peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def worker(step, method, subset, seed, mc_pairs):
    """Run one measurement; print JSON {set: {cpu, delta, alpha, ...}, peak_mb}."""
    from ifc import constraints as cs
    from ifc.model import pair_counts, set_samples

    out = {}
    if method == "mc":
        out = monte_carlo(mc_pairs, seed)
        out["peak_mb"] = _peak_mb()
        print(json.dumps(out))
        return
    conf = cs.configurations(step, "centred")
    for name, cset in cs.standard_sets().items():
        t0 = time.process_time()
        s = set_samples(conf, cset)
        if method == "bruteforce" and subset:
            # random subset of P1 configurations against all P2; extrapolated by the caller
            rng = np.random.default_rng(seed)
            d = np.zeros(90)
            a = np.zeros(90)
            n_p1 = 0
            for sign in cset.signs():
                ps = s.pair_samples(sign)
                n_p1 += ps.beta.size
            frac = min(1.0, subset / max(n_p1, 1))
            t0 = time.process_time()
            for sign in cset.signs():
                ps = s.pair_samples(sign)
                pick = rng.random(ps.beta.size) < frac
                # brute force restricted to picked P1 rows: same loop body as the reference
                sub = _bruteforce_rows(ps, np.flatnonzero(pick))
                d += sub[0]
                a += sub[1]
            cpu = (time.process_time() - t0) / frac
            out[name] = {"cpu": cpu, "extrapolated": True, "fraction": frac}
            continue
        d, a = pair_counts(s, 1.0, method)
        cpu = time.process_time() - t0
        out[name] = {"cpu": cpu, "extrapolated": False, "delta": list(map(float, d)), "alpha": list(map(float, a))}
    out["peak_mb"] = _peak_mb()
    print(json.dumps(out))


def _bruteforce_rows(ps, rows):
    """The brute-force loop of ifc.pairs restricted to the given P1 rows."""
    from ifc.constraints import TOL_DEG, pair_bounds
    from ifc.pairs import angle_bin_index, misalignment, screening_angle

    d = np.zeros(90, np.int64)
    a = np.zeros(90, np.int64)
    t2, t3, b = ps.theta2, ps.theta3, ps.beta
    lo, hi = pair_bounds(t2, t3)
    for p in rows:
        b2 = b[(t2 >= lo[p] - TOL_DEG) & (t3 <= hi[p] + TOL_DEG)] if ps.region_rules else b
        d += np.bincount(angle_bin_index(misalignment(b[p], b2), 1.0, 90), minlength=90)
        a += np.bincount(angle_bin_index(screening_angle(b[p], b2), 1.0, 90), minlength=90)
    return d, a


def monte_carlo(n_pairs, seed):
    """Uniform (P1, P2) pairs of continuous configurations by rejection; per-set histograms."""
    from ifc import constraints as cs
    from ifc import equilibrium as eq
    from ifc.pairs import angle_bin_index, misalignment, screening_angle

    rng = np.random.default_rng(seed)
    out = {}
    for name, cset in cs.standard_sets().items():
        t0 = time.process_time()
        d = np.zeros(90)
        a = np.zeros(90)
        got = 0
        while got < n_pairs:
            m = min(2_000_000, 4 * (n_pairs - got) + 1000)
            t = np.sort(rng.uniform(0, 360, size=(2, m, 2)), axis=2)
            sign = np.where(rng.random(m) < 0.5, 1, -1) if len(cset.signs()) == 2 else np.ones(m, int)
            betas, oks = [], []
            for k in range(2):
                st = eq.solve_disk(t[k, :, 0], t[k, :, 1])
                ok = cset.angle_mask(t[k, :, 0], t[k, :, 1]) & (st.status == eq.OK)
                fm = np.zeros(m, bool)
                for sg in cset.signs():
                    fm |= (sign == sg) & cset.force_mask(st.F2, st.F3, sg)
                ok &= fm
                b = st.beta
                bn, _ = eq.swap_for_negative_c(b, st.A)
                betas.append(np.where(sign < 0, bn, b))
                oks.append(ok)
            ok = oks[0] & oks[1]
            if cset.angles:
                lo, hi = cs.pair_bounds(t[0, :, 0], t[0, :, 1])
                ok &= (t[1, :, 0] >= lo) & (t[1, :, 1] <= hi)
            b1, b2 = betas[0][ok], betas[1][ok]
            take = min(b1.size, n_pairs - got)
            b1, b2 = b1[:take], b2[:take]
            d += np.bincount(angle_bin_index(misalignment(b1, b2), 1.0, 90), minlength=90)
            a += np.bincount(angle_bin_index(screening_angle(b1, b2), 1.0, 90), minlength=90)
            got += take
        out[name] = {
            "cpu": time.process_time() - t0,
            "extrapolated": False,
            "delta": list(map(float, d)),
            "alpha": list(map(float, a)),
        }
    return out


def run(step, method, subset=0, seed=0, mc_pairs=0, root=None):
    """One measurement in a fresh single-thread worker process that imports the `ifc` package of
    ``root`` (a folder holding it, e.g. a copy of an older version for --ab; default this tree),
    first on its PYTHONPATH."""
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    env["PYTHONPATH"] = os.pathsep.join(
        [str(root or ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    )
    cmd = [sys.executable, __file__, "--worker", str(step), method, str(subset), str(seed), str(mc_pairs)]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        raise RuntimeError(f"worker {step} {method} failed:\n{r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def ab_compare(old_root, steps=(2.0, 1.0, 0.5), repeats=3, brute_step=1.0):
    """Side by side: the exact method of the `ifc` package under old_root vs this tree.

    Runs are interleaved (old, new, old, new, ...) in fresh single-thread subprocesses; prints
    the median CPU seconds per set, the old/new ratio, whether the delta and alpha counts are
    identical, and the brute force (P1 subset, extrapolated) over the new median at brute_step.
    """
    rows = [
        f"{'step':>5} {'set':>7} {'old s (med)':>12} {'new s (med)':>12} {'old/new':>8} "
        f"{'identical':>9}   runs old | new"
    ]
    for st in steps:
        old, new = [], []
        for _ in range(repeats):
            old.append(run(st, "exact", root=old_root))
            new.append(run(st, "exact"))
        for name in SETS + ("ALL",):

            def cpu(r):
                return sum(r[x]["cpu"] for x in SETS) if name == "ALL" else r[name]["cpu"]  # noqa: B023  (used in this pass)

            mo = float(np.median([cpu(r) for r in old]))
            mn = float(np.median([cpu(r) for r in new]))
            same = (
                "-"
                if name == "ALL"
                else str(all(old[0][name][q] == r[name][q] for r in new + old for q in ("delta", "alpha")))
            )
            rows.append(
                f"{st:5.2f} {name:>7} {mo:12.3f} {mn:12.3f} {mo / mn:8.1f} {same:>9}   "
                + " ".join(f"{cpu(r):.2f}" for r in old)
                + " | "
                + " ".join(f"{cpu(r):.2f}" for r in new)
            )
        rows.append(
            f"{st:5.2f} peak MB old {max(r['peak_mb'] for r in old):.0f}, new {max(r['peak_mb'] for r in new):.0f}"
        )
        print("\n".join(rows[-6:]), flush=True)
        if st == brute_step:
            bf = run(st, "bruteforce", subset=int(3000 * st * st))
            med_new = {name: float(np.median([r[name]["cpu"] for r in new])) for name in SETS}
            for name in SETS:
                rows.append(
                    f"{st:5.2f} {name:>7} brute ~{bf[name]['cpu']:.1f} s (subset "
                    f"{bf[name]['fraction']:.3f}), brute/new {bf[name]['cpu'] / med_new[name]:.0f}"
                )
            tb = sum(bf[x]["cpu"] for x in SETS)
            rows.append(f"{st:5.2f}     ALL brute ~{tb:.1f} s, brute/new {tb / sum(med_new.values()):.0f}")
            print("\n".join(rows[-5:]), flush=True)
    return rows


def plateau_check(steps=(1.0, 0.5, 0.25), angle_bin=1.0):
    """p(alpha) under 'both' for alpha >= 30: deviation from its mean, per grid and sampling.

    Separates the smooth trend (a linear fit over alpha >= 30) from the bin-to-bin scatter
    about it (grid aliasing, which falls as the step shrinks); also 5 deg bins from the same
    counts.  Prints one line per (step, sampling).
    """
    from ifc.model import run_model

    for step in steps:
        for sampling in ("nodes", "centred"):
            r = run_model(step, sampling, sets=["both"], angle_bin=angle_bin)
            a = r.table[r.table.quantity == "alpha"]
            lo, p = a.bin_lo.to_numpy(), a.pdf.to_numpy()
            sel = lo >= 30
            x, pl = lo[sel] + 0.5 * angle_bin, p[sel]
            dev = pl / pl.mean() - 1
            fit = np.polyval(np.polyfit(x, pl, 1), x)
            res = pl / fit - 1
            per5 = int(round(5.0 / angle_bin))
            c5 = pl[: pl.size // per5 * per5].reshape(-1, per5).mean(1)
            d5 = c5 / c5.mean() - 1
            print(
                f"{step:5.2f}° {sampling:8s} 1°-bin dev {dev.min():+.3f} (at {x[dev.argmin()]:.1f}) "
                f"/ {dev.max():+.3f} (at {x[dev.argmax()]:.1f}); linear trend end/start "
                f"{fit[-1] / fit[0]:.2f}; scatter about trend rms {res.std():.3f}, "
                f"max {np.abs(res).max():.3f}; 5°-bin dev {d5.min():+.3f} / {d5.max():+.3f}",
                flush=True,
            )


def tv(p, q):
    p, q = np.asarray(p, float), np.asarray(q, float)
    return float(0.5 * np.abs(p / p.sum() - q / q.sum()).sum())


def convergence(steps=(2.0, 1.0, 0.5), method="exact"):
    """Markdown table of the headline numbers vs grid step for both samplings."""
    from ifc.model import run_model

    keys = ("A_min", "A_max", "alpha_peak_deg", "alpha50_deg", "delta50_deg")
    rows = [
        "| set | quantity | " + " | ".join(f"{st:g}° {sa}" for sa in ("nodes", "centred") for st in steps) + " |",
        "|---|---|" + "---|" * (2 * len(steps)),
    ]
    res = {(st, sa): run_model(st, sa, method=method).summary for sa in ("nodes", "centred") for st in steps}
    for name in SETS:
        for k in keys:
            vals = [res[(st, sa)][name][k] for sa in ("nodes", "centred") for st in steps]
            rows.append(f"| {name} | {k} | " + " | ".join(f"{v:.4g}" for v in vals) + " |")
    rows.append(
        "| all | seconds | "
        + " | ".join(f"{res[(st, sa)]['seconds']:.1f}" for sa in ("nodes", "centred") for st in steps)
        + " |"
    )
    print("\n".join(rows))


def paper_checks(step=0.5, sampling="centred"):
    """Measured figures behind the paper's verbal statements (README section 'vs the paper')."""
    from ifc.model import run_model

    r = run_model(step, sampling)
    t = r.table

    def q(name, qty):
        d = t[(t.constraint == name) & (t.quantity == qty)]
        return (0.5 * (d.bin_lo + d.bin_hi)).to_numpy(), d.pdf.to_numpy(), d

    out = {}
    x, p, _ = q("none", "delta")
    out["none_delta_pdf_first_last_bin"] = (p[0], p[-1], p[0] / p[-1])
    out["none_delta_max_dev_from_uniform_(pdf*90-1)"] = float(np.max(np.abs(p * 90 - 1)))
    for name in SETS:
        _, p, _ = q(name, "delta")
        out[f"{name}_delta_TV_vs_angles"] = 0.5 * np.sum(np.abs(p - q("angles", "delta")[1]))
        out[f"{name}_delta_TV_vs_forces"] = 0.5 * np.sum(np.abs(p - q("forces", "delta")[1]))
        m = (x >= 1) & (x <= 10)
        out[f"{name}_delta_loglog_slope_1_10"] = float(np.polyfit(np.log(x[m]), np.log(p[m]), 1)[0])
        m = (x >= 10) & (x <= 60)
        out[f"{name}_delta_loglog_slope_10_60"] = float(np.polyfit(np.log(x[m]), np.log(p[m]), 1)[0])
        xb, pb, _ = q(name, "beta")
        m = (xb >= 1) & (xb <= 30)
        out[f"{name}_beta_loglog_slope_1_30"] = float(np.polyfit(np.log(xb[m]), np.log(pb[m]), 1)[0])
        xa, pa, _ = q(name, "alpha")
        out[f"{name}_alpha_peak_bin_centre"] = float(xa[np.argmax(pa)])
        pl = pa[xa >= 30]
        out[f"{name}_alpha_plateau_min_max_over_mean_(alpha>=30)"] = (pl.min() / pl.mean(), pl.max() / pl.mean())
        xA, pA, _ = q(name, "A")
        m = (xA > -1) & (xA < 0)
        dp = np.sign(np.diff(pA[m]))
        out[f"{name}_A_pdf_sign_changes_in_(-1,0)"] = int(np.count_nonzero(np.diff(dp[dp != 0]) != 0))
    xa, pa, _ = q("none", "alpha")
    m = (xa >= 5) & (xa <= 70)
    fit = np.polyfit(xa[m], pa[m], 1)
    out["none_alpha_linear_fit_5_70_(slope,intercept,max_rel_resid)"] = (
        fit[0],
        fit[1],
        float(np.max(np.abs(np.polyval(fit, xa[m]) / pa[m] - 1))),
    )
    for name in SETS:
        out[f"{name}_summary"] = {
            k: r.summary[name][k] for k in ("A_min", "A_max", "alpha_peak_deg", "alpha50_deg", "delta50_deg")
        }
    for k, v in out.items():
        print(f"{k}: {v}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "--paper", action="store_true", help="only print the measured figures behind the paper's wording (0.5 deg)"
    )
    ap.add_argument(
        "--convergence", action="store_true", help="only print the grid-convergence table of the headline numbers"
    )
    ap.add_argument("--no-quarter", action="store_true", help="skip the 0.25 deg grid")
    ap.add_argument("--quick", action="store_true", help="steps 2 and 1 only")
    ap.add_argument(
        "--brute-budget",
        type=float,
        default=60.0,
        help="run the brute force in full only if its estimate is below this (CPU s/set)",
    )
    ap.add_argument(
        "--ab", metavar="OLD_ROOT", help="only compare the exact method of OLD_ROOT/ifc with this tree, side by side"
    )
    ap.add_argument("--repeats", type=int, default=3, help="runs per version for --ab (median)")
    ap.add_argument(
        "--plateau", action="store_true", help="only print the p(alpha) plateau check under 'both' (1, 0.5, 0.25 deg)"
    )
    a = ap.parse_args()
    if a.plateau:
        plateau_check()
        return
    if a.ab:
        ab_compare(Path(a.ab).resolve(), steps=[2.0, 1.0] if a.quick else [2.0, 1.0, 0.5], repeats=a.repeats)
        return
    if a.convergence:
        convergence()
        return
    if a.paper:
        paper_checks()
        return
    steps = [2.0, 1.0] if a.quick else [2.0, 1.0, 0.5] + ([] if a.no_quarter else [0.25])
    res = {}
    for st in steps:
        res[(st, "exact")] = run(st, "exact")
        res[(st, "fft")] = run(st, "fft")
        print(
            f"step {st}: exact {sum(res[(st, 'exact')][s]['cpu'] for s in SETS):.2f} s, "
            f"fft {sum(res[(st, 'fft')][s]['cpu'] for s in SETS):.2f} s",
            flush=True,
        )
    for st in steps:
        # brute force: full at 2 deg, P1 subsets (extrapolated) at finer grids
        if st >= 2.0:
            res[(st, "bruteforce")] = run(st, "bruteforce")
        elif st >= 0.5:
            res[(st, "bruteforce")] = run(st, "bruteforce", subset=int(3000 * st * st))
    mc = {n: run(0, "mc", seed=1, mc_pairs=n) for n in (10_000, 100_000, 1_000_000)}
    finest = min(steps)
    ref = res[(finest, "exact")]

    lines = []
    hdr = (
        f"{'step':>5} {'set':>7} {'exact s':>8} {'fft s':>7} {'brute s':>9} {'brute/exact':>11} "
        f"{'TVd exact':>10} {'TVd fft':>9} {'TVd fft-ex':>10} {'TVa exact':>10}"
    )
    lines.append(hdr)
    for st in steps:
        ex, ff = res[(st, "exact")], res[(st, "fft")]
        bf = res.get((st, "bruteforce"))
        for s in SETS:
            b = bf[s] if bf else None
            bs = "-" if b is None else (("~" if b["extrapolated"] else "") + f"{b['cpu']:.1f}")
            ratio = "-" if b is None else f"{b['cpu'] / ex[s]['cpu']:.0f}"
            lines.append(
                f"{st:5.2f} {s:>7} {ex[s]['cpu']:8.2f} {ff[s]['cpu']:7.2f} {bs:>9} {ratio:>11} "
                f"{tv(ex[s]['delta'], ref[s]['delta']):10.2e} {tv(ff[s]['delta'], ref[s]['delta']):9.2e} "
                f"{tv(ff[s]['delta'], ex[s]['delta']):10.2e} {tv(ex[s]['alpha'], ref[s]['alpha']):10.2e}"
            )
        tot = lambda r: sum(r[s]["cpu"] for s in SETS)  # noqa: E731
        lines.append(
            f"{st:5.2f} {'ALL':>7} {tot(ex):8.2f} {tot(ff):7.2f} "
            f"{('~' if bf and any(bf[s]['extrapolated'] for s in SETS) else '') + (f'{tot(bf):.1f}' if bf else '-'):>9} "
            f"{(f'{tot(bf) / tot(ex):.0f}' if bf else '-'):>11}   peak MB exact {ex['peak_mb']:.0f}, "
            f"fft {ff['peak_mb']:.0f}" + (f", brute {bf['peak_mb']:.0f}" if bf else "")
        )
    lines.append("")
    lines.append(f"Monte Carlo (continuous angles, rejection), TV of delta vs exact {finest} deg grid:")
    for n, r in mc.items():
        lines.append(
            f"  {n:>9} pairs/set: {sum(r[s]['cpu'] for s in SETS):7.2f} s, TV delta "
            + ", ".join(f"{s} {tv(r[s]['delta'], ref[s]['delta']):.1e}" for s in SETS)
            + f", peak MB {r['peak_mb']:.0f}"
        )
    print("\n".join(lines))

    OUT.mkdir(parents=True, exist_ok=True)
    dump = {f"{k[0]}_{k[1]}": v for k, v in res.items()}
    dump.update({f"mc_{n}": v for n, v in mc.items()})
    tmp = OUT / ".ifc_bench.json.tmp"
    tmp.write_text(json.dumps(dump))
    os.replace(tmp, OUT / "ifc_bench.json")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    worst = lambda r: max(tv(r[s]["delta"], ref[s]["delta"]) for s in SETS)  # noqa: E731
    for method, mk in (("exact", "o-"), ("fft", "s-"), ("bruteforce", "^--")):
        pts = []
        for st in steps:
            if (st, method) not in res or st == finest:
                continue
            r = res[(st, method)]
            acc = res[(st, "exact")] if method == "bruteforce" else r  # brute = exact histograms
            pts.append((sum(r[s]["cpu"] for s in SETS), worst(acc), st))
        if pts:
            x, y, lab = zip(*pts)
            ax.loglog(x, y, mk, label=method)
            for xi, yi, li in pts:
                ax.annotate(f"{li:g}°", (xi, yi), fontsize=7)
    x = [sum(r[s]["cpu"] for s in SETS) for r in mc.values()]
    y = [worst(r) for r in mc.values()]
    ax.loglog(x, y, "x:", label="Monte Carlo")
    ax.set_xlabel("CPU seconds, all four sets (one core)")
    ax.set_ylabel(f"max over sets of TV(p(δ), exact {finest}° grid)")
    ax.set_title("IFC pair statistics: speed vs accuracy (~ = extrapolated brute force)")
    ax.legend()
    fig.tight_layout()
    from ifc.figures import save_figure

    save_figure(fig, OUT / "ifc_speed_accuracy.png", dpi=120)
    print(f"wrote {OUT / 'ifc_speed_accuracy.png'}")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--worker":
        step, method, subset, seed, mc_pairs = sys.argv[2:7]
        worker(float(step), method, int(subset), int(seed), int(mc_pairs))
    else:
        main()

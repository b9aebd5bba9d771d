#!/usr/bin/env python3
"""Apply each of the hand-written one-line mutations below to a scratch copy of the repository, run the
fast tests against it, and report which tests fail (a mutation no test catches is a gap in the suite).

    python tests/mutation/listed.py [--tests FILE ...] [--only NAME ...] [--out results.json]

The working tree is never changed: the copy lives in a temporary folder (the compiled helpers
postproc/*.so are copied with it).  Exit status 1 when some mutation survives.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# name -> (file, original text, mutated text); each original occurs exactly once in its file
MUTATIONS = {
    "alpha50_plus_1deg": (
        "postproc/pipeline.py",
        '"alpha50_deg": _nan_to_none(pc.quantile(0.5)),',
        '"alpha50_deg": _nan_to_none(pc.quantile(0.5) + 1.0),',
    ),
    "bands_lo_hi_equal_cdf": ("postproc/cdfs.py", "lo, hi = np.percentile(bs, [2.5, 97.5], axis=0)", "lo = hi = f"),
    "alpha_peak_zero": ("postproc/pipeline.py", '"alpha_peak_deg": _nan_to_none(pc.peak()),', '"alpha_peak_deg": 0.0,'),
    "uniform_alpha_linear": ("postproc/cdfs.py", "        return x**2\n", "        return x\n"),
    "disk_volume_2piR2": ("postproc/stress.py", "return np.pi * r**2", "return 2 * np.pi * r**2"),
    "above_mean_ignored": (
        "postproc/pipeline.py",
        "opts.alpha_max, pr.sigma2, opts.above_mean\n",
        "opts.alpha_max, pr.sigma2, False\n",
    ),
    "contact_lever_is_R_n": (
        "postproc/pipeline.py",
        "        li = geometry.minimum_image(cp - xi, box)\n        lj = geometry.minimum_image(cp - xj, box)\n",
        "        li, lj = stress.radius_levers(ii, jj, n, atoms.radius)\n",
    ),
    "timestep_check_off": (
        "postproc/pipeline.py",
        'if opts.layout != "fcf" and ps.timestep != as_.timestep:',
        "if False:",
    ),
    "coincident_check_off": (
        "postproc/pipeline.py",
        "bad = np.nonzero(~(dist > 0))[0]",
        "bad = np.nonzero(np.zeros(len(dist), bool))[0]",
    ),
    "duplicate_id_check_off": ("postproc/pipeline.py", "        if (cnt > 1).any():\n", "        if False:\n"),
}

FAST_TESTS = [
    "tests/test_statistics_exact.py",
    "tests/test_postproc_physics.py",
    "tests/test_postproc_readers.py",
    "tests/test_postproc_conventions.py",
    "tests/test_postproc_cli.py",
    "tests/test_postproc_kernels.py",
]
SKIP_DIRS = {
    ".git",
    ".venv",
    ".dev-tools",
    "mutants",
    "results",
    "work",
    "logs",
    ".snakemake",
    "__pycache__",
    ".pytest_cache",
}


def scratch_copy(dest: Path) -> Path:
    """The repository without its history, environments and results, under ``dest``."""

    def ignore(d, names):
        return [n for n in names if n in SKIP_DIRS or n.endswith(".tmp")]

    shutil.copytree(ROOT, dest / "repo", ignore=ignore, symlinks=True)
    return dest / "repo"


def run_tests(repo: Path, tests: list[str]) -> tuple[int, list[str], float]:
    """(pytest exit code, failing test ids, seconds) of ``tests`` in ``repo``."""
    # the peer data where the tests in the repository find it; an unlisted skip must not count as a catch
    peer = os.environ.get("POSTPROC_PEER_DIR", str(ROOT.parent / "shared" / "peer" / "force-chain-finder"))
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "SKIP_POLICY": "warn", "POSTPROC_PEER_DIR": peer}
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rf", "-p", "no:cacheprovider", "-o", "addopts=", *tests],
        cwd=repo,
        capture_output=True,
        text=True,
        env=env,
    )
    failed = sorted(set(re.findall(r"^(?:FAILED|ERROR) (\S+)", proc.stdout, flags=re.M)))
    return proc.returncode, failed, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tests", nargs="+", default=FAST_TESTS)
    ap.add_argument("--only", nargs="+", choices=sorted(MUTATIONS), default=None)
    ap.add_argument("--out", default=None, help="write the results as JSON here")
    a = ap.parse_args(argv)
    names = a.only or list(MUTATIONS)
    results = {}
    with tempfile.TemporaryDirectory(prefix="listed-mutations-") as tmp:
        repo = scratch_copy(Path(tmp))
        rc, failed, _ = run_tests(repo, a.tests)
        if rc != 0:
            print(f"the unmutated copy fails: {failed}", file=sys.stderr)
            return 2
        for name in names:
            rel, old, new = MUTATIONS[name]
            path = repo / rel
            text = path.read_text()
            if text.count(old) != 1:
                print(f"{name}: the original text occurs {text.count(old)} times in {rel}", file=sys.stderr)
                return 2
            path.write_text(text.replace(old, new))
            try:
                rc, failed, secs = run_tests(repo, a.tests)
            finally:
                path.write_text(text)
            results[name] = {"file": rel, "caught": rc != 0, "failing_tests": failed, "seconds": round(secs, 1)}
            print(f"{name:26s} {'caught' if rc else 'SURVIVED'}  ({len(failed)} failing, {secs:.0f} s)")
            for t in failed:
                print(f"    {t}")
    if a.out:
        Path(a.out).write_text(json.dumps({"tests": a.tests, "mutations": results}, indent=2) + "\n")
    return 0 if all(r["caught"] for r in results.values()) else 1


if __name__ == "__main__":
    sys.exit(main())

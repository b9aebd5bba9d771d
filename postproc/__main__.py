"""CLI: ``python -m postproc analyse ...`` and ``python -m postproc compare ...``."""

from __future__ import annotations

import argparse
import json
import math
import sys


def finite(text: str) -> float:
    """argparse type: a finite number (NaN and infinities refused)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def non_negative(text: str) -> float:
    """argparse type: a finite number >= 0."""
    v = finite(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is negative (must be >= 0)")
    return v


def integer_at_least(low: int):
    """argparse type: an integer >= ``low``."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"{text!r} is below {low} (must be an integer >= {low})")
        return v

    parse.__name__ = f"integer >= {low}"
    return parse


def json_names(option: str, text: str | None) -> list | None:
    """The JSON list of column names or keywords given to ``option`` (ValueError naming it)."""
    if text is None:
        return None
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(
            f"{option} {text!r}: not JSON ({e.msg} at character {e.pos}); expected a JSON list "
            f'of names, e.g. \'["pos","id","force"]\''
        ) from None
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ValueError(f"{option} {text!r}: expected a JSON list of names (strings), got {type(value).__name__}")
    return value


def _analyse(a) -> int:
    from .pipeline import Options, analyse
    from .readers import read_meta

    meta = read_meta(a.pairs[0]) if a.pairs else {}
    dim = a.dim if a.dim is not None else int(meta.get("dimension", 2))
    layout = a.layout or meta.get("layout") or ("lammps" if meta.get("pair_columns") else "liggghts")
    from .scene import Funnel

    opts = Options(
        layout=layout,
        dim=dim,
        alpha_max=a.alpha_max,
        case=a.case or a.out,
        volume=a.volume,
        lever=a.lever,
        tensor=a.tensor,
        sigma1=a.sigma1,
        min_contacts=a.min_contacts,
        pile_phi=a.pile_phi,
        sample=a.sample,
        funnel=Funnel(*a.funnel) if a.funnel else None,
        above_mean=a.above_mean,
        mu=a.mu,
        pair_keywords=json_names("--pair-keywords", a.pair_keywords),
        pair_columns=json_names("--pair-columns", a.pair_columns),
        history_size=a.history_size,
        ifc_csv=a.ifc,
        use_ifc_model=a.ifc_model,
        n_boot=a.n_boot,
        seed=a.seed,
        isotropic_tol=a.isotropic_tol,
        parquet_compression=a.parquet_compression,
        y_window=tuple(a.y_window) if a.y_window else None,
        write_parquet=not a.no_parquet,
    )
    s = analyse(a.pairs, a.atoms, a.out, opts)
    q = s["quantities"]
    print(
        f"[postproc] {s['case']}: {s['counts']['snapshots']} snapshots, {s['counts']['contacts']} contacts, "
        f"{s['counts']['particles']} particles, {s['counts']['rattlers']} rattlers, "
        f"{s['counts']['chains']} chains; alpha50 = {q['alpha']['alpha50_deg']} deg; "
        f"{s['seconds']['total']:.2f} s -> {a.out}"
    )
    return 0


def _compare(a) -> int:
    from .compare import compare

    compare(a.analyses, a.labels, a.out, ifc_csv=a.ifc, table=a.table)
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m postproc")
    sub = p.add_subparsers(dest="cmd", required=True)
    an = sub.add_parser("analyse", help="dumps -> particles/contacts parquet, cdfs.csv, summary.json")
    an.add_argument("--pairs", nargs="+", required=True, help="pair (dump local) files, in time order")
    an.add_argument("--atoms", nargs="+", required=True, help="particle (dump custom) files, in time order")
    an.add_argument("--out", required=True, help="output directory")
    an.add_argument(
        "--layout",
        choices=["liggghts", "lammps", "fcf"],
        default=None,
        help="pair layout (default: from meta.json next to the pair dump, else liggghts)",
    )
    an.add_argument(
        "--dim",
        type=int,
        choices=[2, 3],
        default=None,
        help="2: xy-block tensors, disk area; 3: full tensors, sphere volume (default: meta.json 'dimension', else 2)",
    )
    an.add_argument("--alpha-max", type=finite, default=90.0, help="chain threshold alpha_max in DEGREES")
    an.add_argument("--case", default=None, help="case name used in cdfs.csv/summary.json")
    an.add_argument("--volume", choices=["auto", "disk", "sphere"], default="auto")
    an.add_argument("--lever", choices=["auto", "radius", "split", "overlap", "contact"], default="auto")
    an.add_argument(
        "--tensor",
        choices=["auto", "symmetric", "unsymmetrised"],
        default="auto",
        help="principal axes of the symmetric part, or of the unsymmetrised tensor (general "
        "eigen-solution, minor = most negative real eigenvalue; the authors' tool); "
        "auto: unsymmetrised for --layout fcf, else symmetric",
    )
    an.add_argument(
        "--sigma1",
        choices=["auto", "in-plane", "3d"],
        default="auto",
        help="sigma1 = the other in-plane eigenvalue, or the largest real eigenvalue of the 3x3 "
        "tensor (in a monolayer max(in-plane sigma1, 0): the authors' tool); "
        "auto: 3d for --layout fcf, else in-plane",
    )
    an.add_argument(
        "--min-contacts",
        type=integer_at_least(1),
        default=2,
        help="particles with fewer loaded contacts are rattlers (no statistics, no chains) [-]",
    )
    an.add_argument(
        "--sample",
        choices=["stressed", "chains"],
        default="stressed",
        help="statistics over every stressed particle, or only over force-chain members and the "
        "contacts between them (the authors' tool reports chain members; with --alpha-max 90 "
        "every cluster of >= 3 particles with a compressive minor stress)",
    )
    an.add_argument(
        "--pile-phi",
        type=finite,
        default=None,
        help="dense pile only: per snapshot, lower the window's top to the pile surface, the top of "
        "the highest 5 d_p height bin below which every bin has area fraction >= PHI [-] "
        "(needs --funnel)",
    )
    an.add_argument(
        "--funnel",
        nargs=4,
        type=finite,
        default=None,
        metavar=("OUTLET_Y", "PSI", "OPENING", "WALL_TOP_Y"),
        help="static hopper funnel for --pile-phi: outlet height, wall angle to the horizontal [deg], "
        "outlet width, wall top height [dump length units]",
    )
    an.add_argument(
        "--isotropic-tol",
        type=non_negative,
        default=1e-2,
        help="flag particles with |sigma1-sigma2| <= TOL (|sigma1|+|sigma2|) as near-isotropic "
        "(principal axes ill-defined); counted in summary.json [-]",
    )
    an.add_argument(
        "--y-window",
        nargs=2,
        type=finite,
        default=None,
        metavar=("LO", "HI"),
        help="analyse only particles with LO <= y <= HI [dump length units] and contacts between two "
        "of them; stresses still sum all contacts (rules/scripts/analyse_sim.py sets it per scene)",
    )
    an.add_argument(
        "--above-mean", action="store_true", help="chains only through particles with |sigma2| above the mean"
    )
    an.add_argument(
        "--mu", type=non_negative, default=0.5, help="friction coefficient for atan(mu) (meta.json 'mu' wins)"
    )
    an.add_argument(
        "--pair-keywords", default=None, help='LIGGGHTS keywords as JSON list, e.g. \'["pos","id","force"]\''
    )
    an.add_argument("--pair-columns", default=None, help="LAMMPS pair columns as JSON list")
    an.add_argument("--history-size", type=integer_at_least(0), default=3, help="LIGGGHTS history values per contact")
    an.add_argument("--ifc", default=None, help="IFC distributions.csv (default: import ifc)")
    an.add_argument(
        "--ifc-model", action="store_true", help="without --ifc: import the ifc package and run its model (slow)"
    )
    an.add_argument(
        "--n-boot", type=integer_at_least(1), default=200, help="bootstrap replicas of the 95 %% bands (>= 1)"
    )
    an.add_argument("--seed", type=integer_at_least(0), default=0)
    an.add_argument(
        "--no-parquet", action="store_true", help="write only cdfs.csv and summary.json (no particles/contacts tables)"
    )
    an.add_argument(
        "--parquet-compression",
        choices=["none", "lz4", "snappy", "zstd"],
        default="none",
        help="parquet codec (none is fastest: lz4 costs ~0.3 s per 1e6 particle rows, ~4x smaller)",
    )
    an.set_defaults(func=_analyse)
    cp = sub.add_parser("compare", help="Fig. 4(b)-(f) from several analysis dirs + IFC + uniform-beta")
    cp.add_argument("--analyses", nargs="+", required=True, help="analysis dirs (one per case)")
    cp.add_argument("--labels", nargs="+", default=None, help="legend labels (default: case names)")
    cp.add_argument("--ifc", default=None, help="IFC distributions.csv (default: import ifc)")
    cp.add_argument("--out", required=True, help="figure path (png/pdf)")
    cp.add_argument("--table", default=None, help="KS/alpha50 table CSV (default: <out stem>_table.csv)")
    cp.set_defaults(func=_compare)
    a = p.parse_args(argv)
    from .readers import DumpFormatError

    try:
        return a.func(a)
    except (DumpFormatError, ValueError) as e:
        print(f"postproc: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # a file that cannot be read or written (missing, permissions, full disk)
        where = e.filename or ""
        print(f"postproc: error: {where + ': ' if where else ''}{e.strerror or e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

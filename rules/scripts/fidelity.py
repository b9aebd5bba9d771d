"""Snakemake script of rule ``fidelity``: statements.csv, values.csv and statements.md.

Reads every analysis the study lists (``snakemake.input.summaries`` / ``cdfs``, in the order of
``workflow_lib.fidelity_analyses``), the run folders and the IFC model's outputs; writes each
output under a temporary name in its folder and renames it, so a failed job leaves no
complete-looking file.  The statements and their criteria live in ``postproc/fidelity.py``.
"""
import os
import re
import sys
from pathlib import Path

from postproc import fidelity

_ANALYSIS = re.compile(r"/fidelity/analysis/([^/]+)/([^/]+)/([^/]+)/seed(\d+)/summary\.json$")
_SIM = re.compile(r"/sim/([^/]+)/([^/]+)/seed(\d+)/?$")


def _atomic(path, text):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def main(sm) -> int:
    analyses = []
    for summary, table in zip(sm.input.summaries, sm.input.cdfs):
        m = _ANALYSIS.search(str(summary))
        if m is None:
            raise ValueError(f"{summary}: not a fidelity analysis path")
        analyses.append((m.group(1), m.group(2), m.group(3), int(m.group(4)), summary, table))
    sims = {}
    for sim in sm.input.sims:
        m = _SIM.search(str(sim))
        if m is not None:
            sims[(m.group(1), m.group(2), int(m.group(3)))] = Path(sim)
    study = fidelity.load_study(sm.params.study, analyses, sims, sm.input.ifc_summary, sm.input.ifc_distributions)
    statements, values = fidelity.evaluate(study)
    shear = fidelity.shear_states(study)
    _atomic(sm.output.statements, statements.to_csv(index=False))
    _atomic(sm.output.values, values.to_csv(index=False))
    _atomic(sm.output.section, fidelity.markdown(statements, shear, study.main))
    for _, r in statements.iterrows():
        print(f"{r['key']}: {r['verdict']} {r['reproduced_under']}")
    return 0


if __name__ == "__main__" and "snakemake" in globals():
    with open(snakemake.log[0], "w") as log:  # noqa: F821
        sys.stdout = log
        sys.exit(main(snakemake))  # noqa: F821

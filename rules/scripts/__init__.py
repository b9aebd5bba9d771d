"""Python helpers and job scripts of the Snakemake workflow: :mod:`rules.scripts.configcheck`
(preset resolution and validation), :mod:`rules.scripts.workflow_lib` (wildcards, deck variables,
command lines) and the scripts the rules run (``analyse_sim.py``, ``publish.py``, ...)."""

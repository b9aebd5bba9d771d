"""The Snakemake workflow's rules (``*.smk``); their Python helpers are :mod:`rules.scripts`."""

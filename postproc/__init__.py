"""Post-processing of DEM contact dumps: per-particle stress, beta/A/delta/alpha per contact,
force chains, pooled CDFs and the paper's Fig. 4.  See postproc/README.md."""
from .readers import DumpFormatError  # noqa: F401

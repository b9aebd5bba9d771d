"""Post-processing of DEM contact dumps: per-particle stress, beta/A/delta/alpha per contact,
force chains, pooled CDFs and the paper's Fig. 4.  See postproc/README.md."""


def __getattr__(name):
    # DumpFormatError is imported on first use, so that ``postproc.atomic`` (standard library
    # only, used by the launcher inputs/run.py) does not pull numpy, pandas and pyarrow in
    if name == "DumpFormatError":
        from .readers import DumpFormatError

        return DumpFormatError
    raise AttributeError(f"module 'postproc' has no attribute {name!r}")

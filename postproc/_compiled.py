"""One loader for the project's compiled helpers (``_fastparse.so``, ``_kernels.so``, built by
``make setup``), shared by :mod:`postproc.readers` and :mod:`postproc.kernels`.

Each helper has an environment switch (``POSTPROC_PARSER``, ``POSTPROC_KERNELS``) taking
``auto`` (load the library when it is built, else use the pure-Python/numpy path), ``c``
(the library must load: a missing one is an error naming the file and the fix) or the name
of the fallback path (never load it).
"""

from __future__ import annotations

import ctypes
import os
from collections.abc import Callable
from pathlib import Path

_HERE = Path(__file__).resolve().parent


def load_library(
    filename: str, env_var: str, fallback: str, declare: Callable[[ctypes.CDLL], None]
) -> ctypes.CDLL | None:
    """``postproc/<filename>`` loaded with ctypes and passed through ``declare`` (which sets
    argtypes / restype), or None when ``$env_var`` is ``fallback`` or, with ``auto``, when the
    library does not load.  Any other value of ``$env_var`` is a ValueError naming it."""
    want = os.environ.get(env_var, "auto")
    if want not in ("auto", "c", fallback):
        raise ValueError(f"{env_var}={want!r}: expected auto, c or {fallback}")
    if want == fallback:
        return None
    path = _HERE / filename
    try:
        lib = ctypes.CDLL(str(path))
    except OSError as exc:
        if want == "c":
            raise RuntimeError(f"{env_var}=c but {path} does not load ({exc}); build it with `make setup`") from None
        return None
    declare(lib)
    return lib

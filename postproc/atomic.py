"""Publishing a folder of results so that a reader sees the old set or the new set, never a mix.

Used by ``inputs/run.py`` (a simulation's folder), ``postproc analyse`` (its four outputs) and
``rules/scripts/publish.py`` (every workflow output set).  The protocol for putting a complete
new folder ``new`` at ``dest``:

1. when ``dest`` does not exist: one ``rename(new, dest)``;
2. else, where the kernel offers it (Linux ``renameat2(RENAME_EXCHANGE)``), one atomic exchange
   of the two folders, then the old set (now at ``new``) is removed;
3. else: ``rename(dest, <dest>.old-<pid>)``, ``rename(new, dest)``, then the old set is removed.

A kill at any point leaves the complete old set or the complete new set at ``dest``, except in
case 3 between its two renames, where ``dest`` is absent and the old set waits at
``<dest>.old-<pid>``: :func:`recover` (called by every publisher before it starts) puts it back.
The old set is removed only once the new one is in place.

:func:`write_text` writes one file the same way (temporary file and rename).

Standard library only.
"""

from __future__ import annotations

import ctypes
import errno
import os
import re
import shutil
import tempfile
from pathlib import Path

#: names of the scratch folders of this protocol: ``<name>.tmp-<pid>``, ``.<name>.new-<pid>``, ``<name>.old-<pid>``
_SCRATCH = re.compile(r"\.(?:tmp|new|old)-(\d+)$")

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False when unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    rc = fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP):  # not offered here
        return False
    raise OSError(err, os.strerror(err), str(b))


def is_scratch(name: str) -> bool:
    """Whether a file name is one of this protocol's scratch folders (see :data:`_SCRATCH`)."""
    return _SCRATCH.search(name) is not None


def pid_alive(pid: int) -> bool:
    """Whether a process of this id runs on this machine."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale(folder: Path, prefix: str = "") -> None:
    """Remove the scratch folders (``*.tmp-<pid>``, ``*.new-<pid>``) in ``folder`` whose names start
    with ``prefix`` and whose process no longer runs (left by a killed publisher)."""
    folder = Path(folder)
    if not folder.is_dir():
        return
    for entry in folder.iterdir():
        m = _SCRATCH.search(entry.name)
        if (
            m
            and entry.name.startswith(prefix)
            and ".old-" not in entry.name
            and int(m.group(1)) != os.getpid()
            and not pid_alive(int(m.group(1)))
        ):
            shutil.rmtree(entry, ignore_errors=True)


def old_copies(dest: Path) -> list[Path]:
    """Old sets left aside by an interrupted step 3, newest first."""
    dest = Path(dest)
    olds = list(dest.parent.glob(glob_escape(dest.name) + ".old-*")) if dest.parent.is_dir() else []
    return sorted(olds, key=lambda p: p.stat().st_mtime_ns, reverse=True)


def glob_escape(name: str) -> str:
    return "".join(f"[{c}]" if c in "*?[" else c for c in name)


def recover(dest: Path) -> Path | None:
    """Put back the old set that an interrupted publish left aside (``dest`` absent, an
    ``<dest>.old-*`` present); returns the folder restored, or None.  Extra old copies are removed."""
    dest = Path(dest)
    olds = old_copies(dest)
    restored = None
    if olds and not os.path.lexists(dest):
        os.rename(olds[0], dest)
        restored, olds = olds[0], olds[1:]
    for p in olds:
        shutil.rmtree(p, ignore_errors=True)
    return restored


def swap_in(new: Path, dest: Path) -> None:
    """Put the complete folder ``new`` at ``dest`` (a sibling on the same file system), replacing
    any previous ``dest`` only once ``new`` is in place (module docstring)."""
    new, dest = Path(new), Path(dest)
    if not os.path.lexists(dest):
        os.rename(new, dest)
        return
    if not dest.is_dir() or dest.is_symlink():
        raise NotADirectoryError(f"{dest}: exists and is not a folder; refusing to replace it")
    if _exchange(new, dest):
        shutil.rmtree(new, ignore_errors=True)  # now holds the old set
        return
    old = dest.with_name(f"{dest.name}.old-{os.getpid()}")
    shutil.rmtree(old, ignore_errors=True)
    os.rename(dest, old)
    _between_renames()
    os.rename(new, dest)
    shutil.rmtree(old, ignore_errors=True)


def _between_renames() -> None:
    """Hook between the two renames of step 3 (tests inject a failure here)."""


def write_text(path, text: str, mode: int = 0o644) -> None:
    """Write one file whole: ``text`` into a temporary file in ``path``'s folder (created if
    needed), then renamed over ``path``, so a reader sees the old file or the new one; the
    temporary file is removed if writing fails."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp_", suffix=path.suffix, dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class PublishError(ValueError):
    """A set of files cannot be published as asked (the message says why)."""


def publish_files(files: dict[str, Path], dest_dir: Path, skip: tuple[str, ...] = ()) -> None:
    """Move the files ``{name: source}`` into ``dest_dir`` as one set: a sibling folder is built
    holding every other file of ``dest_dir`` (hard links, or copies where links fail; entries
    named in ``skip`` and the sources' own folder are left out) plus the new files, then swapped
    in with :func:`swap_in`.  A reader of ``dest_dir`` sees all old files or all new ones.

    ``dest_dir`` must be the set's own folder: one that holds sub-folders (other than ``skip``) is
    refused with PublishError, since other writers may be at work inside them."""
    dest_dir = Path(dest_dir)
    recover(dest_dir)
    remove_stale(dest_dir)
    sources = {Path(s).resolve() for s in files.values()}
    source_dirs = {s.parent for s in sources}
    keep = []
    if dest_dir.is_dir():
        for entry in dest_dir.iterdir():
            if entry.name in files or entry.name in skip or entry.resolve() in source_dirs or is_scratch(entry.name):
                continue
            if entry.is_dir() and not entry.is_symlink():
                raise PublishError(
                    f"{dest_dir}: holds the folder {entry.name!r}; the outputs need a folder "
                    f"of their own (they are published by replacing the folder as a whole)"
                )
            keep.append(entry)
    elif os.path.lexists(dest_dir):
        raise PublishError(f"{dest_dir}: exists and is not a folder")
    parent = dest_dir.parent
    parent.mkdir(parents=True, exist_ok=True)
    new = parent / f".{dest_dir.name}.new-{os.getpid()}"
    shutil.rmtree(new, ignore_errors=True)
    new.mkdir()
    try:
        for entry in keep:
            _link_copy(entry, new / entry.name)
        for name, src in files.items():
            if _same_device(src, new):
                os.replace(src, new / name)
            else:
                shutil.move(str(src), new / name)
        swap_in(new, dest_dir)
    finally:
        if new.exists():
            shutil.rmtree(new, ignore_errors=True)


def _same_device(a, b) -> bool:
    try:
        return os.stat(a).st_dev == os.stat(b).st_dev
    except OSError:
        return False


def _link(src, dst):
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _link_copy(src: Path, dst: Path) -> None:
    if src.is_symlink():
        os.symlink(os.readlink(src), dst)
    else:
        _link(src, dst)

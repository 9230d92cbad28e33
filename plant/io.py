"""Atomic file writes: a reader sees the old file or the new one, never half of one."""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable
from pathlib import Path

#: Mode requested for a new file; the kernel removes the process umask from it,
#: so the result is what ``open(path, "w")`` would give (0o644 under umask 022).
_NEW_FILE_MODE = 0o666


def atomic_write(path, write: Callable, mode: str = "wb") -> Path:
    """Call ``write(fh)`` on a temporary file beside ``path``, then rename it over ``path``.

    Parameters
    ----------
    path : str or Path
        Target file; its directory is created if missing.
    write : callable
        ``write(fh)`` fills the open file object.
    mode : {"wb", "w"}
        Binary or text mode of ``fh``.

    Returns
    -------
    Path
        ``path``.

    Notes
    -----
    The temporary file is created with ``os.open(..., O_CREAT | O_EXCL, 0o666)``
    rather than ``tempfile.mkstemp``, whose 0600 would survive the rename and
    make a written record unreadable to colleagues: the kernel applies the
    umask at creation, so the file gets the permissions of any newly created
    file (``0o666 & ~umask``) without reading the umask, which cannot be done
    without briefly changing it for every thread of the process. An existing
    target's mode is not carried over; the file is new.
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"mode must be 'wb' or 'w', got {mode!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):  # O_EXCL: a name taken by another writer is retried
        tmp = path.parent / f".{path.name}.{secrets.token_hex(4)}.tmp"
        try:
            fd = os.open(tmp, flags, _NEW_FILE_MODE)
            break
        except FileExistsError:
            continue
    else:
        raise FileExistsError(f"no free temporary name beside {str(path)!r}")
    try:
        with os.fdopen(fd, mode) as fh:
            write(fh)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path

"""Reading a user's input file safely: one place for the checks every file input needs.

A parameter file, a vendor model, an ELF or a saved detector may be given as a folder, a
FIFO (opening one waits for a writer forever) or a device such as ``/dev/zero`` (reading one
never ends). :func:`read_regular_file` refuses those by a ``stat`` before any open, caps the
size, and opens without blocking; the caller names the problem in its own terms from the
:class:`~reflexsim.errors.UnreadableFileError` it raises.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import UnreadableFileError

__all__ = ["read_regular_file"]


def read_regular_file(path: str | os.PathLike, max_bytes: int, expected: str) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes`` of them.

    Parameters
    ----------
    path : path-like
        The file.
    max_bytes : int
        Largest size accepted (bytes).
    expected : str
        What the file should be, for the message ("a TOML file", "a model file").

    Raises
    ------
    UnreadableFileError
        Missing, a directory, not a regular file (a FIFO, socket or device), larger than
        ``max_bytes`` (``size`` set), or unreadable.
    """
    name = str(Path(path))
    try:
        st = os.stat(path)
    except FileNotFoundError as exc:
        raise UnreadableFileError(name, "file not found", "missing",
                                  strerror=exc.strerror) from None
    except OSError as exc:
        raise UnreadableFileError(name, f"cannot read: {exc.strerror or exc}", "unreadable",
                                  strerror=exc.strerror) from None
    if stat.S_ISDIR(st.st_mode):
        raise UnreadableFileError(name, f"is a directory, expected {expected}", "directory")
    if not stat.S_ISREG(st.st_mode):
        raise UnreadableFileError(name, "not a regular file (a FIFO, socket or device)",
                                  "special")
    if st.st_size > max_bytes:
        raise UnreadableFileError(name, f"{st.st_size} bytes, more than the {max_bytes} "
                                        f"{expected} may have", "too_big", size=st.st_size)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # never wait (raced into a FIFO)
        with os.fdopen(fd, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise UnreadableFileError(name, f"cannot read: {exc.strerror or exc}", "unreadable",
                                  strerror=exc.strerror) from None
    if len(data) > max_bytes:  # grew since the stat
        raise UnreadableFileError(name, f"more than the {max_bytes} bytes {expected} may "
                                        "have", "too_big", size=len(data))
    return data

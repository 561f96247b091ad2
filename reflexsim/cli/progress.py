"""Progress of long work on standard error: a tqdm bar with rate and ETA, never on standard
output (so ``--json`` output stays clean), silenced by ``--quiet``."""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["progress"]


def progress(total: int | None, desc: str, unit: str = "it", *, quiet: bool = False,
             file: Any = None) -> Any:
    """A :class:`tqdm.tqdm` progress bar on ``file`` (standard error) with elapsed time and
    ETA.

    Parameters
    ----------
    total : int or None
        Steps expected (``None``: a counter without ETA).
    desc, unit : str
        Label and step unit.
    quiet : bool
        Show nothing.
    """
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=file or sys.stderr, disable=quiet,
                leave=False, dynamic_ncols=True)

"""Where the data folders (``netlists/``, ``firmware/``) are: inside an installed wheel or
in the checkout.

The top-level ``netlists/`` and ``firmware/`` folders of the repository are the source of
truth; building a wheel copies them into the package as ``reflexsim/_data/`` (see
``setup.py``), so an installed ``reflexsim`` finds them there and a checkout (or an editable
install) finds them beside the package.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["PACKAGE_DATA", "data_dir"]

#: Folder of the data shipped inside a wheel.
PACKAGE_DATA = Path(__file__).resolve().parent / "_data"
_CHECKOUT = Path(__file__).resolve().parents[1]


def data_dir(name: str) -> Path:
    """The folder ``name`` (``"netlists"`` or ``"firmware"``): the wheel's copy if installed,
    else the checkout's."""
    shipped = PACKAGE_DATA / name
    return shipped if shipped.is_dir() else _CHECKOUT / name

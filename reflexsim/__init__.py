"""reflexsim: a robot gripper's bio-inspired reflex arc as a mixed-signal simulation."""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _dist_version

try:  # pyproject.toml is the only place the version is written
    __version__ = _dist_version("reflexsim")
except PackageNotFoundError:  # pragma: no cover - a source tree that was never installed
    __version__ = "0+unknown"

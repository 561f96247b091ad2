"""Packaging hook: ship the top-level ``netlists/`` and ``firmware/`` folders (the source of
truth, kept where the Arduino IDE and ngspice users expect them) inside the wheel as
``reflexsim/_data/``, where :func:`reflexsim.resources.data_dir` finds them once installed.
Everything else is declared in ``pyproject.toml``."""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

DATA_DIRS = ("netlists", "firmware")
_SKIP = shutil.ignore_patterns("__pycache__", "*.pyc", "*.o", "*.elf", "*.hex")


class build_py_with_data(build_py):  # noqa: N801 - setuptools command naming
    """``build_py`` that also copies the data folders into the built package."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install reads them from the checkout
        root = Path(__file__).resolve().parent
        target = Path(self.build_lib) / "reflexsim" / "_data"
        for name in DATA_DIRS:
            dest = target / name
            if dest.exists():
                shutil.rmtree(dest)
            shutil.copytree(root / name, dest, ignore=_SKIP)


setup(cmdclass={"build_py": build_py_with_data})

"""Build hook: ship the top-level ``prolog/`` and ``ontology_ttl/`` inside the wheel.

Everything else about the package is declared in pyproject.toml.  Those two folders stay at
the top of the repository (users asked for that layout), outside the ``recover`` package, and
setuptools' package data cannot reach outside a package's directory; so ``build_py`` copies
them into ``recover/_data/`` of the build, where :mod:`recover.resources` finds them through
``importlib.resources``.  An editable install does not need the copies (resources.py then
uses the checkout's folders) and gets none, so editing ``prolog/`` takes effect at once.
"""
from __future__ import annotations

import os
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent

#: (top-level folder, glob patterns of what the service reads from it at run time).
DATA = {
    "prolog": ("*.pl", "generated/*.pl"),
    # ontology_ttl/data/ holds AI2-THOR transcripts only the tests read: not shipped.
    "ontology_ttl": ("*.ttl",),
}


def data_files() -> list[tuple[Path, str]]:
    """``(source file, path inside the wheel)`` of every shipped data file."""
    out: list[tuple[Path, str]] = []
    for folder, patterns in DATA.items():
        for pattern in patterns:
            for src in sorted((ROOT / folder).glob(pattern)):
                if src.is_file():
                    rel = src.relative_to(ROOT).as_posix()
                    out.append((src, f"recover/_data/{rel}"))
    return out


class BuildPyWithData(build_py):
    """``build_py`` that also copies the repository's Prolog and Turtle into recover/_data."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        for src, rel in data_files():
            target = os.path.join(self.build_lib, *rel.split("/"))
            self.mkpath(os.path.dirname(target))
            self.copy_file(str(src), target, preserve_mode=False)

    def get_outputs(self, include_bytecode: bool = True) -> list[str]:
        outputs = list(super().get_outputs(include_bytecode))
        if not getattr(self, "editable_mode", False):
            outputs += [os.path.join(self.build_lib, *rel.split("/")) for _, rel in data_files()]
        return outputs


setup(cmdclass={"build_py": BuildPyWithData})

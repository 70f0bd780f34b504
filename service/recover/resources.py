"""Where the service's data files are: ``prolog/``, ``ontology_ttl/`` and the compile cache.

Why one module: the Prolog sources and the Turtle ontology are top-level folders of the
repository (users asked for that layout), outside the ``recover`` package.  A wheel therefore
carries copies of them as package data under ``recover/_data/`` (the build hook in
``setup.py`` puts them there), and the service must find whichever of the two layouts it runs
from.  Every lookup of those folders goes through this module, so no other code guesses with
``Path(__file__).parents[...]``.

* From a checkout (an editable install, or ``PYTHONPATH=service``) the repository's own
  ``prolog/`` and ``ontology_ttl/`` are used, so an edit there is seen at once.
* From a wheel, ``importlib.resources.files("recover") / "_data"`` holds them.

The installed copies are read-only by contract: nothing is ever written inside
site-packages.  When the shipped compiled ontology is stale (a lab edited the installed
Turtle, or a newer compiler format), it is recompiled into :func:`cache_dir` instead (see
:func:`recover.compiler.current_ontology`).
"""
from __future__ import annotations

import os
import tempfile
from importlib import resources
from pathlib import Path

__all__ = [
    "DATA_PACKAGE_DIR",
    "cache_dir",
    "compiled_ontology",
    "data_root",
    "from_source_tree",
    "ontology_ttl_dir",
    "prolog_dir",
    "required_files",
    "static_dir",
]

#: Where a wheel keeps the copies, relative to the ``recover`` package.
DATA_PACKAGE_DIR = "_data"

#: The checkout this module lives in, if it is one (``service/recover/resources.py``).
_CHECKOUT = Path(__file__).resolve().parents[2]


def _package_dir() -> Path:
    """The installed ``recover`` package as a directory on disk.

    SWI-Prolog loads files by path, so a zipped install (zipimport) cannot work; say so
    clearly instead of failing later inside Prolog.
    """
    root = resources.files("recover")
    path = Path(str(root))
    if not path.is_dir():
        raise RuntimeError(f"the recover package at {root} is not a directory on disk "
                           "(zipped installs are not supported: SWI-Prolog loads files by path)")
    return path


def _is_checkout(root: Path) -> bool:
    return (root / "prolog" / "load.pl").is_file() and (root / "ontology_ttl").is_dir()


def data_root() -> Path:
    """The directory holding ``prolog/`` and ``ontology_ttl/`` side by side: the installed
    package data when there is some (a wheel), otherwise the checkout."""
    data = _package_dir() / DATA_PACKAGE_DIR
    if (data / "prolog" / "load.pl").is_file():
        return data
    if _is_checkout(_CHECKOUT):
        return _CHECKOUT
    raise RuntimeError(
        f"no Prolog sources: neither the installed package data ({data}/prolog) nor a "
        f"checkout ({_CHECKOUT}/prolog); was the wheel built without its data files?")


def from_source_tree() -> bool:
    """True when running from a checkout (its top-level ``prolog/`` and ``ontology_ttl/``
    are used, and may be written by ``recover compile``); False from an installed wheel."""
    return data_root() == _CHECKOUT


def prolog_dir() -> Path:
    """``prolog/``: ``load.pl``, the rule modules and ``generated/ontothor.pl``."""
    return data_root() / "prolog"


def ontology_ttl_dir() -> Path:
    """``ontology_ttl/``: OntoThor's Turtle files (the source of the compiled ontology)."""
    return data_root() / "ontology_ttl"


def compiled_ontology() -> Path:
    """The shipped compiled ontology, ``prolog/generated/ontothor.pl``."""
    return prolog_dir() / "generated" / "ontothor.pl"


def static_dir() -> Path:
    """The Swagger UI assets served at ``/docs`` (ordinary package data of ``recover``)."""
    return _package_dir() / "static"


def _writable_dir(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(path, os.W_OK | os.X_OK)


def cache_dir() -> Path:
    """A writable directory for compiled ontologies: ``$XDG_CACHE_HOME/recover/ontology``
    (``~/.cache/recover/ontology``), or a per-user directory under the system temp dir when
    the home cache cannot be written (a container user without a home, a read-only home)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    preferred = Path(base) / "recover" / "ontology"
    if _writable_dir(preferred):
        return preferred
    uid = os.getuid() if hasattr(os, "getuid") else os.getpid()
    fallback = Path(tempfile.gettempdir()) / f"recover-{uid}" / "ontology"
    fallback.mkdir(parents=True, exist_ok=True)
    return fallback


def required_files() -> list[Path]:
    """Every data file the service needs at run time (checked by the tests and the wheel
    test): the Prolog modules, the compiled ontology, the Turtle files and the UI assets."""
    prolog = prolog_dir()
    files = sorted(prolog.glob("*.pl")) + [compiled_ontology()]
    files += sorted(ontology_ttl_dir().glob("*.ttl"))
    files += sorted(p for p in static_dir().iterdir() if p.is_file())
    return files

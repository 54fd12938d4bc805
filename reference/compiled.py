"""Which of the model's two forms runs: the mypyc extension or the Python source
(spec/model.md section 7).

The install compiles the package ``reference/model/`` (setup.py) and writes, beside it, the
digest of the sources it compiled. :func:`choose` (run by ``reference/__init__.py`` before
anything imports the model) keeps the extension only while that digest is the digest of the
sources now there; otherwise, and whenever ``HELP_ALLIANCE_PURE=1``, it puts a finder first on
``sys.meta_path`` that imports the package and each of its modules from its ``.py`` file.
This module uses the standard library only: setup.py loads it on its own to write the digest.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.abc
import importlib.util
import os
import sys
import warnings
from collections.abc import Sequence
from importlib.machinery import EXTENSION_SUFFIXES, ModuleSpec
from pathlib import Path
from types import ModuleType

MODEL = Path(__file__).parent / "model"
"""The model's sources: the package setup.py compiles."""
DIGEST = "compiled-from.sha256"
"""The file in the compiled package that holds the :func:`sources_digest` it was built from."""


def sources_digest(package: Path = MODEL) -> str:
    """The SHA-256 over every ``.py`` file of the package: each name and content, by name."""
    h = hashlib.sha256()
    for source in sorted(package.glob("*.py")):
        h.update(source.name.encode() + b"\0")
        h.update(hashlib.sha256(source.read_bytes()).digest())
    return h.hexdigest()


class SourceFinder(importlib.abc.MetaPathFinder):
    """Imports the package ``name`` and its modules from the ``.py`` files in ``directory``,
    ahead of the path finder, which would take an extension module of the same name first."""

    def __init__(self, name: str, directory: Path) -> None:
        self.name = name
        self.directory = directory

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> ModuleSpec | None:
        if fullname == self.name:
            return importlib.util.spec_from_file_location(
                fullname,
                self.directory / "__init__.py",
                submodule_search_locations=[str(self.directory)],
            )
        parent, _, module = fullname.rpartition(".")
        if parent != self.name:
            return None
        return importlib.util.spec_from_file_location(fullname, self.directory / f"{module}.py")


def choose(name: str = "reference.model") -> None:
    """Run the model's sources unless the extension beside them was compiled from them."""
    if not any((MODEL / f"__init__{suffix}").exists() for suffix in EXTENSION_SUFFIXES):
        return  # no extension: the path finder finds the sources
    if os.environ.get("HELP_ALLIANCE_PURE") != "1":
        record = MODEL / DIGEST
        built = record.read_text(encoding="ascii").strip() if record.exists() else None
        if built == sources_digest():
            return
        warnings.warn(
            f"{MODEL} has changed since it was compiled: running the source "
            "(reinstall, pip install -e ., to compile it again)",
            RuntimeWarning,
            stacklevel=3,
        )
    sys.meta_path.insert(0, SourceFinder(name, MODEL))


def model_source(name: str) -> ModuleType:
    """The package ``reference/model/`` run as Python source, as a package called ``name``
    (its modules import each other relatively, so they are ``name``'s modules too)."""
    sys.meta_path.insert(0, SourceFinder(name, MODEL))
    return importlib.import_module(name)

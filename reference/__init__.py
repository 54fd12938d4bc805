"""help-supporting ALLIANCE, executable: scenarios, the transition function, traces, simulation.

The rules live in :mod:`reference.model` and nowhere else (spec/model.md). The install
compiles that file with mypyc (setup.py); the extension is used only while it was built from
the source now beside it, and ``HELP_ALLIANCE_PURE=1`` runs the source in any case.
"""

import hashlib
import importlib.util
import os
import sys
import warnings
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path
from types import ModuleType


def _run_model_source_unless_compiled_from_it() -> None:
    here = Path(__file__).parent
    if not any((here / f"model{suffix}").exists() for suffix in EXTENSION_SUFFIXES):
        return
    source = here / "model.py"
    if os.environ.get("HELP_ALLIANCE_PURE") != "1":
        record = here / "model.py.sha256"
        built = record.read_text(encoding="ascii").strip() if record.exists() else None
        if built == hashlib.sha256(source.read_bytes()).hexdigest():
            return
        warnings.warn(
            f"{source} has changed since it was compiled: running the source "
            "(reinstall, pip install -e ., to compile it again)",
            RuntimeWarning,
            stacklevel=2,
        )
    globals()["model"] = model_source("reference.model")


def model_source(name: str) -> ModuleType:
    """``reference/model.py`` run as Python source, as a module called ``name``."""
    source = Path(__file__).parent / "model.py"
    spec = importlib.util.spec_from_file_location(name, source)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {source}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # while it runs: its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


_run_model_source_unless_compiled_from_it()

"""The build: the packages pyproject.toml declares, with ``reference/model.py`` compiled by mypyc.

The model's source stays the one semantics: mypyc compiles that file unchanged into an
extension module that Python imports in its place (twice the speed of the interpreter on
the explorer's and the oracle's searches; README "Speed"). A build that cannot compile (no C
compiler, or ``HELP_ALLIANCE_PURE=1`` at install) installs the source alone. Beside the
extension the build writes the SHA-256 of the source it compiled (``model.py.sha256``), and
``reference/__init__.py`` runs the source instead of an extension built from other text.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

SOURCE = "reference/model.py"


class BuildModel(build_ext):  # type: ignore[misc]
    def finalize_options(self) -> None:
        # mypycify type-checks the whole import graph, so it runs once a build is asked
        # for, not each time pip loads this file for metadata.
        self.compiled = False
        if os.environ.get("HELP_ALLIANCE_PURE") == "1":
            self.distribution.ext_modules = []
        else:
            try:
                from mypyc.build import mypycify

                self.distribution.ext_modules = mypycify([SOURCE], opt_level="3")
                self.compiled = True
            except Exception as exc:  # any failure leaves the source in use
                self.distribution.ext_modules = []
                self.warn(f"the model is not compiled ({exc}); it runs as Python source")
        super().finalize_options()

    def run(self) -> None:
        if not self.compiled:
            return
        try:
            super().run()
        except Exception as exc:  # no compiler: the source stays in use
            for ext in self.extensions:
                Path(self.get_ext_fullpath(ext.name)).unlink(missing_ok=True)
            self.warn(f"the model is not compiled ({exc}); it runs as Python source")
            return
        digest = hashlib.sha256(Path(SOURCE).read_bytes()).hexdigest()
        target = Path(self.get_ext_fullpath("reference.model")).parent / "model.py.sha256"
        target.write_text(digest + "\n", encoding="ascii")


# The placeholder makes setuptools run build_ext; BuildModel puts mypyc's extensions in.
setup(
    ext_modules=[Extension("reference.model", sources=[])],
    cmdclass={"build_ext": BuildModel},
)

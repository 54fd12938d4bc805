"""The build: the packages pyproject.toml declares, with the package ``reference/model/``
compiled by mypyc.

The model's sources stay the one semantics: mypyc compiles those files unchanged into
extension modules that Python imports in their place (twice the speed of the interpreter on
the explorer's and the oracle's searches; README "Speed"). A build that cannot compile (no C
compiler, or ``HELP_ALLIANCE_PURE=1`` at install) installs the sources alone. Beside the
extensions the build writes the digest of the sources it compiled
(``reference/model/compiled-from.sha256``, ``reference.compiled.sources_digest``), and
``reference/compiled.py`` runs the sources instead of an extension built from other text.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

PACKAGE = Path("reference/model")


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

                sources = sorted(str(p) for p in PACKAGE.glob("*.py"))
                # One group: the modules call each other as C functions, and the shared
                # library is reference/model__mypyc beside the package.
                self.distribution.ext_modules = mypycify(
                    sources, opt_level="3", group_name="reference.model"
                )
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
        # reference/compiled.py, on its own: importing the package would choose a model.
        spec = importlib.util.spec_from_file_location("compiled", "reference/compiled.py")
        if spec is None or spec.loader is None:
            raise RuntimeError("cannot load reference/compiled.py")
        compiled = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(compiled)
        target = Path(self.get_ext_fullpath("reference.model.__init__")).parent / compiled.DIGEST
        target.write_text(compiled.sources_digest(PACKAGE) + "\n", encoding="ascii")


# The placeholder makes setuptools run build_ext; BuildModel puts mypyc's extensions in.
setup(
    ext_modules=[Extension("reference.model", sources=[])],
    cmdclass={"build_ext": BuildModel},
)

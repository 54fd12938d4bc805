"""help-supporting ALLIANCE, executable: scenarios, the transition function, traces, simulation.

The rules live in the package :mod:`reference.model` and nowhere else (spec/model.md). The
install compiles that package with mypyc (setup.py); :mod:`reference.compiled` uses the
extension only while it was built from the sources now beside it, and
``HELP_ALLIANCE_PURE=1`` runs the sources in any case.
"""

from reference import compiled

compiled.choose()

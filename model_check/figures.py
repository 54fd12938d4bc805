"""The figures' one entry to matplotlib, an optional extra (``help-alliance[plot]``).

A command that draws asks :func:`pyplot` for the module; without matplotlib installed it gets a
one-line error that says how to install it (exit 2), never an ImportError's traceback.
"""

from __future__ import annotations

from types import ModuleType

from reference.errors import InputError


class PlotUnavailable(InputError):
    """matplotlib is missing: the message says what to install (exit 2)."""


def pyplot() -> ModuleType:
    """matplotlib's pyplot on the file-only Agg backend."""
    try:
        import matplotlib
    except ImportError:
        raise PlotUnavailable(
            "this figure needs matplotlib: pip install 'help-alliance[plot]'"
        ) from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt

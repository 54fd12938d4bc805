"""The figures' entry to matplotlib (issue 15 section 4): without the extra, one line that
says how to install it."""

from __future__ import annotations

import sys

import pytest

from model_check.figures import PlotUnavailable, pyplot


def test_without_matplotlib_the_error_says_how_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import now raises ImportError
    with pytest.raises(PlotUnavailable, match=r"pip install 'help-alliance\[plot\]'"):
        pyplot()


def test_with_matplotlib_it_draws_to_files_only() -> None:
    plt = pyplot()
    assert plt.get_backend().lower() == "agg"

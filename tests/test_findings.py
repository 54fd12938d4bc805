"""docs/findings.md is what ``help-alliance findings`` makes (issue 15 section 7): every number
in it comes from the checks, the sweep and the experiment, not from a hand."""

from __future__ import annotations

from pathlib import Path

import pytest

from model_check.cli import main
from model_check.standard import ROOT

pytest.importorskip("matplotlib")


def test_the_committed_findings_are_the_ones_the_command_makes(tmp_path: Path) -> None:
    """The whole page regenerated (about 25 s) is the committed one, text for text, and its
    two figures are written beside it (docs/findings/)."""
    assert main(["findings", "--out", str(tmp_path)]) == 0
    made = (tmp_path / "findings.md").read_text(encoding="utf-8")
    assert made == (ROOT / "docs" / "findings.md").read_text(encoding="utf-8")
    for figure in ("completion.png", "makespan.png"):
        assert (tmp_path / "findings" / figure).stat().st_size > 0
        assert (ROOT / "docs" / "findings" / figure).is_file()

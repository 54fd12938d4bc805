"""``help-alliance promela``: write the Promela twin of a scenario (spec/spin.md)."""

from model_check.spin.cli import add_promela_parser as add_parser
from model_check.spin.cli import run_promela as run

__all__ = ["add_parser", "run"]

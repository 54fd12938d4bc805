"""The model's rules in force and its table of hearing (spec/model.md sections 1 and 3).

A mutant is the model with one rule switched off (spec/checking.md section 4): these tests
require that each is exactly that, so that a mutant test breaks the rule it names and no
other. A misspelt switch (``rules.arbitraton``) is a mypy error, since ``Rules`` is a typed
record; nothing here needs to test that.
"""

from __future__ import annotations

import dataclasses

from reference.model import MESSAGE_KINDS, MODEL, MUTANTS, Rules, rules_of
from reference.model.robot import HEARING

from .conftest import make


def _switched_off(rules: Rules) -> list[str]:
    return [
        f.name
        for f in dataclasses.fields(Rules)
        if getattr(rules, f.name) != getattr(MODEL, f.name)
    ]


def test_the_model_has_every_rule_in_force() -> None:
    """Section 1, "Rules in force": the model is every switch on."""
    assert all(getattr(MODEL, f.name) is True for f in dataclasses.fields(Rules))
    assert rules_of(make()) is MODEL


def test_every_mutant_switches_off_exactly_one_rule() -> None:
    """spec/checking.md section 4: each mutant differs from the model in one switch, each in
    its own, and the scenario that names it runs it."""
    switched = {}
    for name, mutant in MUTANTS.items():
        off = _switched_off(mutant.rules)
        assert len(off) == 1, (name, off)
        assert getattr(mutant.rules, off[0]) is False
        switched[name] = off[0]
        assert rules_of(dataclasses.replace(make(), mutant=name)) is mutant.rules
    assert len(set(switched.values())) == len(switched), switched


def test_hearing_has_one_handler_per_message_kind_in_kind_order() -> None:
    """Section 3, step 3b: ``HEARING[kind]`` is what hearing a message of that kind does."""
    assert [h.__name__ for h in HEARING] == [f"hear_{kind}" for kind in MESSAGE_KINDS]

"""The model's rules in force, its normalised records and its table of hearing (spec/model.md
sections 1, 2.3 and 3).

A mutant is the model with one rule switched off (spec/checking.md section 4): these tests
require that each is exactly that, so that a mutant test breaks the rule it names and no
other. A misspelt switch (``rules.arbitraton``) is a mypy error, since ``Rules`` is a typed
record; nothing here needs to test that.
"""

from __future__ import annotations

import dataclasses

from hypothesis import given, settings
from hypothesis import strategies as st

from model_check.strategies import runs, scenarios
from reference.model import (
    IDLE,
    MESSAGE_KINDS,
    MODEL,
    MUTANTS,
    NONE,
    REQUESTER_PHASES,
    SEARCH_PHASES,
    VARIANTS,
    Rules,
    rules_of,
)
from reference.model.robot import HEARING
from reference.scenario import HEAVY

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


@settings(max_examples=80, deadline=None)
@given(st.data())
def test_every_record_is_normalised(data: st.DataObject) -> None:
    """spec/model.md section 2.3, "Normalisation": at the end of every update, a field that
    carries no information has its fixed value (elapsed 0 outside the search phases,
    active_age and send_age 0 when idle, partner_age tau without a partner, rtype heavy
    outside the requester phases), so that states alike are equal; on every robot of every
    state of random runs, under every variant."""
    sc = data.draw(scenarios())
    sc = dataclasses.replace(sc, variant=data.draw(st.sampled_from(sorted(VARIANTS))))
    for _, state in data.draw(runs(sc, max_ticks=40)):
        for i, r in enumerate(state.robots):
            tau = sc.robots[i].params.tau
            assert r.phase in SEARCH_PHASES or r.elapsed == 0, (i, r)
            assert r.behaviour != IDLE or (r.active_age, r.send_age) == (0, 0), (i, r)
            assert r.partner != NONE or r.partner_age == tau, (i, r)
            assert r.phase in REQUESTER_PHASES or r.rtype == HEAVY, (i, r)

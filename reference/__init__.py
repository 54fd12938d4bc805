"""help-supporting ALLIANCE, executable: scenarios, the transition function, traces, simulation.

The rules live in :mod:`reference.model` and nowhere else (spec/model.md).
"""

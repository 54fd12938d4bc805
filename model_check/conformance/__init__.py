"""Conformance: is a logged run of another implementation one the model allows?

``oracle`` judges a log (spec/conformance.md), ``explain`` words a divergence from the
model's own factors, and ``vectors`` writes the checked-in logs that every oracle must judge
as expected (traces/conformance/).
"""

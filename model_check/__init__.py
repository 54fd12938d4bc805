"""The drivers of the reference model: the explorer, the conformance oracle and the command line.

- ``engine``: the seam every engine plugs into (bounds, findings, verdicts);
- ``bfs/``: the Python engine, breadth-first over ``reference.model`` itself;
- ``properties``: the catalogue of spec/properties.md, as data;
- ``counterexample``: ITF traces written, read and confirmed, whatever engine found them;
- ``conformance/``: the oracle that judges another implementation's logs, and its vectors;
- ``commands``: what check, conform and replay do, returning ``report`` records;
- ``render``: those records as text and JSON;
- ``cli/``: the ``help-alliance`` command line, which parses and renders;
- ``standard``: the standard set and its pins; ``strategies``, ``bench``: tools.
"""

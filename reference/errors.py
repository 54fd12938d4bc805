"""The project's exceptions: one base, and one branch for input the user must fix.

Everything the project raises on purpose is a :class:`HelpAllianceError`. An
:class:`InputError` means the input (a scenario, a trace, a log, a flag, an output path) is
not what it must be: the command line prints its one-line message and exits 2 (README
"Command line"). Any other exception reaching the command line is a bug.
"""


class HelpAllianceError(Exception):
    """Raised on purpose by help-alliance."""


class InputError(HelpAllianceError, ValueError):
    """Bad input: the message names the file, line or field and what was expected (exit 2)."""

"""``python -m model_check``: the twin of the ``help-alliance`` command."""

import sys

from model_check.cli import main

sys.exit(main())

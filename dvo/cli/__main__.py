"""`python -m dvo.cli ...`: the `dvo` command (the interpreter of a virtual environment, without its scripts)."""

import sys

from dvo.cli import main

sys.exit(main())

"""``python -m leafshell``: the command line (leafshell.cli)."""

import sys

from leafshell.cli import main

sys.exit(main())

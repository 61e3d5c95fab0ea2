import sys

from leafshell.cli import main

sys.exit(main())

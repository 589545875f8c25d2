"""``python -m flypath`` runs the command line."""

import sys

from flypath.cli import main

sys.exit(main())

"""``python -m socialpoint`` runs the command line."""

import sys

from socialpoint.cli import main

sys.exit(main())

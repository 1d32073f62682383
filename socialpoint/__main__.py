"""``python -m socialpoint`` runs the command line."""

import sys

from socialpoint.console import main

sys.exit(main())

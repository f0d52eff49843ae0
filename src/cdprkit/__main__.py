"""``python -m cdprkit`` runs the ``cdpr`` command line."""

import sys

from .cli import main

sys.exit(main())

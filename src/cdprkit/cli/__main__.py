"""``python -m cdprkit.cli`` runs the ``cdpr`` command line."""

import sys

from . import main

sys.exit(main())

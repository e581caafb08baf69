"""``python -m sb3_pushgrasp`` runs the ``sb3-pushgrasp`` command."""

import sys

from sb3_pushgrasp.cli import main

sys.exit(main())

"""``python -m impedlib`` runs the console script."""

import sys

from .course.cli import main

sys.exit(main())

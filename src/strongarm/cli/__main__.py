"""``python -m strongarm.cli``."""

import sys

from . import main

sys.exit(main())

"""``python -m strongarm.serve``: the planning service (:mod:`strongarm.serve.command`)."""

import sys

from .command import main

if __name__ == "__main__":
    sys.exit(main())

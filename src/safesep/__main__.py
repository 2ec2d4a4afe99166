"""``python -m safesep``: the command line (:mod:`safesep.cli`)."""

import sys

from .cli import main

sys.exit(main())

"""``python -m touchdown``: the command line."""

import sys

from touchdown.interfaces.cli import main

sys.exit(main())

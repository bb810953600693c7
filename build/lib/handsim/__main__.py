"""``python -m handsim``: the command line, as the ``handsim`` script."""

import sys

from handsim.cli import main

sys.exit(main())

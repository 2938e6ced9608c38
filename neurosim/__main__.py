"""``python -m neurosim``: the command line, as the ``neurosim`` console script."""
import sys

from neurosim.cli import main

sys.exit(main())

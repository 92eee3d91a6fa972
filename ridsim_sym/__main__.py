"""`python -m ridsim_sym ...`: the `ridsim` command."""
import sys

from .cli import main

sys.exit(main())

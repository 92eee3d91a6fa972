"""`python -m ridsim_sym.cli ...`: the `ridsim` command, as `python -m ridsim_sym` is."""
import sys

from .main import main

sys.exit(main())

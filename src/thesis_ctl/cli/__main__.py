"""``python -m thesis_ctl.cli``."""

import sys

from thesis_ctl.cli import main

sys.exit(main())

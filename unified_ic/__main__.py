"""``python -m unified_ic``."""

import sys

from unified_ic.cli import main

sys.exit(main())

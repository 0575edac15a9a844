"""``python -m darepro.cli``."""

import sys

from darepro.cli import main

sys.exit(main())

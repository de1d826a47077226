"""``python -m trailersim.ssp …`` (see :mod:`trailersim.ssp.cli`)."""

import sys

from .cli import main

sys.exit(main())

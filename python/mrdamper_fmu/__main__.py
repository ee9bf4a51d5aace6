"""``python -m mrdamper_fmu``: the sweep's command line (``mrdamper-sweep``, ``mrdamper_fmu.sweep``)."""

import sys

from .sweep import main

sys.exit(main())

"""``python -m lmifb.reproduce``: see :mod:`lmifb.reproduce.run`."""

import sys

from lmifb.reproduce.run import main

sys.exit(main())

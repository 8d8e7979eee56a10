"""``python -m lmifb.cli``: the same as the ``lmifb`` command."""

import sys

from lmifb.cli import main

sys.exit(main())

"""``python -m lmifb.cli``: the same as the ``lmifb`` command."""

from lmifb.cli import main_entry

main_entry()

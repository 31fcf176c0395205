"""``python -m flbbinn.cli``: the command line."""

from . import main

main()

"""Sub-commands of the ``reconkin`` command line, one module each.

Each module defines ``NAME`` (the sub-command), ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int``; :mod:`reconkin.cli` finds them.
They parse nothing themselves beyond argparse and call the library.
"""

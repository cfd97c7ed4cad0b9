"""The ``pathopt`` commands, one module each: ``add_parser(sub)`` registers the command's parser on the
subparsers ``sub`` (its ``func`` default is the module's ``run``), ``run(args)`` runs it and returns the
exit code. The commands parse and print; the work is below them (:mod:`pathopt.options` for the
options they share, and the library modules)."""

#: The command modules, in the order ``pathopt --help`` lists them.
COMMANDS = ("length", "bench", "optimize", "export", "demo", "reproduce", "run", "pareto", "view")

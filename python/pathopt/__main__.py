"""``python -m pathopt``: the pathopt command line (see :mod:`pathopt.cli`)."""
from pathopt.cli import main

raise SystemExit(main())

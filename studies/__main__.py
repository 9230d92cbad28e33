"""Run the studies command line: ``python -m studies``."""

from .cli import main

raise SystemExit(main())

"""Run the studies command line: ``python -m studies``."""

from pantobench.cli import main

raise SystemExit(main())

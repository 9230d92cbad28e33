"""``python -m pantobench.cli``: the ``pantobench`` command."""

from pantobench.cli import main

raise SystemExit(main())

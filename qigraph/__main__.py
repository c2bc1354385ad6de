"""``python -m qigraph``: the command line."""

from .cli import main

raise SystemExit(main())

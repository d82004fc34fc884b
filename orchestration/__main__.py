"""``python -m passive_arm``: the ``passive-arm`` command line."""

from passive_arm.cli import main

raise SystemExit(main())

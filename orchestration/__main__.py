"""``python -m passive_arm``: the ``passive-arm`` command line."""

from passive_arm.cli import main

# The guard keeps a worker process that imports this module from running the command.
if __name__ == "__main__":
    raise SystemExit(main())

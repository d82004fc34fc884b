"""FMI plumbing: the one framework, the model scripts under ``models/`` and their build."""

# Every FMU ships a partial copy of this package (the framework alone) in its resources, and
# a host process that loads an FMU before importing this package gets that copy as `fmus`.
# Extending the search path keeps the rest of the installed package (the build) importable.
from pkgutil import extend_path

__path__ = extend_path(__path__, __name__)

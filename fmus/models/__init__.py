"""The FMU models: one module per model (``<name>.py``, the FMU class, named as the model
identifier), with its readme ``<name>.md`` (equations, variables) and its reference result
``<name>_ref.csv`` (the default experiment, compared against by the tests) beside it.
Models are found by listing this folder (:func:`passive_arm.fmus.build.discover_models`)."""

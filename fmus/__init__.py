"""FMI plumbing: the one framework, the model scripts under ``models/`` and their build."""

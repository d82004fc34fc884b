"""Developer tools, not user commands: the benchmark behind ``passive-arm bench``
(:mod:`.bench`) and the regeneration of each FMU's reference result
(:mod:`.references`)."""

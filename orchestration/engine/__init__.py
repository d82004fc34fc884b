"""The co-simulation engine: FMI access to the FMUs (:mod:`.fmi`), scenario files
(:mod:`.scenario`), the system they describe checked against the FMUs (:mod:`.system`),
the master that runs it, composed of a coupling scheme (:mod:`.coupling`), observers
(:mod:`.observers`) and event handling (:mod:`.events`) (:mod:`.master`), and the run's
result and files (:mod:`.results`)."""

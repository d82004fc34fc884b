"""The system for other FMI tools: an SSP 1.0 archive and its run by libcosim
(:mod:`.ssp`), the closed loop as one fmpy container FMU (:mod:`.container`), and the
exports of the command line (:mod:`.export`)."""

"""What a run shows: metrics computed from the recorded signals (:mod:`.metrics`), figures
(:mod:`.plots`, :mod:`.sweep_plots`), the paper's claims judged and written as a report
(:mod:`.report`), the actuator comparison's numbers and report (:mod:`.actuator_report`),
and an animation of the arm (:mod:`.animation`). Nothing here runs a co-simulation."""

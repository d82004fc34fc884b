"""The physics of the passive arm, knowing nothing of FMI: rigid-body model
(:mod:`.arm`), constrained dynamics of the braked joints (:mod:`.constrained`), reduced
models of the paper (:mod:`.reduced`), friction, uncertainty and disturbances
(:mod:`.disturbance`), the integrator with brakes (:mod:`.simulator`), and the joint-1
actuator models (:mod:`.actuators`)."""

"""One FMU instance driven through fmpy's raw FMI calls, with logging on and names."""

import gc

from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from passive_arm.engine.fmi import FmuLogger


class Instance:
    """An instance of ``fmu`` (unzipped at ``unzipped``) reading ``real_outputs`` (and
    ``integer_outputs``) by name."""

    def __init__(self, fmu, unzipped, real_outputs, integer_outputs=(), name="instance"):
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.real_outputs = [self.vr[n] for n in real_outputs]
        self.integer_outputs = [self.vr[n] for n in integer_outputs]
        self.logger = FmuLogger()
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=name)
        self.slave.instantiate(loggingOn=True, callbacks=self.logger.callbacks)

    def start(self, reals=None, integers=None):
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.set(reals or {}, integers)
        self.slave.exitInitializationMode()

    def set(self, reals, integers=None):
        if reals:
            self.slave.setReal([self.vr[n] for n in reals], list(reals.values()))
        if integers:
            self.slave.setInteger([self.vr[n] for n in integers], list(integers.values()))

    def outputs(self):
        values = self.slave.getReal(self.real_outputs)
        if self.integer_outputs:
            values += self.slave.getInteger(self.integer_outputs)
        return values

    def check_state_round_trip(self, continuation):
        """Save the FMU state here, run ``continuation()`` (which steps on and returns what
        to compare), then check that restoring the state, directly and after a serialize
        round trip, repeats it exactly. Returns the first continuation's result."""
        state = self.slave.getFMUstate()
        serialized = self.slave.serializeFMUstate(state)
        first = continuation()
        self.slave.setFMUstate(state)
        assert continuation() == first
        self.slave.setFMUstate(self.slave.deSerializeFMUstate(serialized))
        assert continuation() == first
        self.slave.freeFMUstate(state)
        return first

    def free(self):
        self.slave.terminate()
        # An exception inside the FMU leaves reference cycles through the model's Python
        # objects; collect them while the FMU's library is still loaded.
        gc.collect()
        self.slave.freeInstance()

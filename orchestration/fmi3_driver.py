"""fmpy's FMI 3.0 co-simulation slave behind the FMI 2.0 calls the master makes of an FMU2Slave,
so that the master, the FMU server of a HIL run and the tests drive both versions alike and a
system may mix them.

The calls map one to one, except: FMI 3.0 has no setupExperiment (its times go with
fmi3EnterInitializationMode, so they are kept until then); Real and Integer are Float64 and
Int32; a doStep whose FMU asks to terminate the simulation with an OK status is refused like
a discarded one, since the master has no event handling to offer it."""

from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave


class Fmi3Driver:
    def __init__(self, **kwargs):
        self.fmu = FMU3Slave(**kwargs)
        self.start_time, self.stop_time = 0.0, None

    def instantiate(self, log):
        """`log(status, message)` receives the FMU's log messages."""
        self.fmu.instantiate(loggingOn=True, logMessage=lambda env, status, category, message: log(
            status, message.decode(errors="replace") if message else ""))

    def setupExperiment(self, tolerance=None, startTime=0.0, stopTime=None):
        self.start_time, self.stop_time = startTime, stopTime

    def enterInitializationMode(self):
        self.fmu.enterInitializationMode(startTime=self.start_time, stopTime=self.stop_time)

    def exitInitializationMode(self):
        self.fmu.exitInitializationMode()

    def doStep(self, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint=True):
        _, terminate, _, _ = self.fmu.doStep(currentCommunicationPoint, communicationStepSize,
                                             noSetFMUStatePriorToCurrentPoint)
        if terminate:
            raise FMICallException(function="fmi3DoStep", status=2)

    def getReal(self, vrs):
        return self.fmu.getFloat64(vrs)

    def getInteger(self, vrs):
        return self.fmu.getInt32(vrs)

    def setReal(self, vrs, values):
        self.fmu.setFloat64(vrs, values)

    def setInteger(self, vrs, values):
        self.fmu.setInt32(vrs, values)

    def setBoolean(self, vrs, values):
        self.fmu.setBoolean(vrs, values)

    def setString(self, vrs, values):
        self.fmu.setString(vrs, values)

    def getFMUstate(self):
        return self.fmu.getFMUState()

    def setFMUstate(self, state):
        self.fmu.setFMUState(state)

    def freeFMUstate(self, state):
        self.fmu.freeFMUState(state)

    def serializeFMUstate(self, state):
        return self.fmu.serializeFMUState(state)

    def deSerializeFMUstate(self, data):
        return self.fmu.deserializeFMUState(data)

    def terminate(self):
        self.fmu.terminate()

    def reset(self):
        self.fmu.reset()

    def freeInstance(self):
        self.fmu.freeInstance()

"""Thin, explicit helpers over fmpy's FMI 2.0 co-simulation calls."""

from __future__ import annotations

from ctypes import byref

from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

FMI2_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")


class FmuLogger:
    """Collects an FMU instance's log messages, so errors can quote the FMU's own text.

    Pass :attr:`callbacks` to ``FMU2Slave.instantiate(loggingOn=True, callbacks=...)``.
    """

    def __init__(self):
        self.messages: list[tuple[str, str, str, str]] = []
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # fmpy's proxy formats the printf-style varargs of the FMI logger signature.
        addLoggerProxy(byref(self.callbacks))

    def _log(self, _env, instance_name, status, category, message):
        def text(raw):
            return raw.decode("utf-8", "replace") if raw else ""

        label = FMI2_STATUS[status] if 0 <= status < len(FMI2_STATUS) else str(status)
        self.messages.append((text(instance_name), label, text(category), text(message)))

    def text(self) -> str:
        """All messages so far, one per line: ``instance [status] message``."""
        return "\n".join(f"{inst} [{status}] {msg}" for inst, status, _cat, msg in self.messages)

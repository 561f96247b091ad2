"""The one error hierarchy of reflexsim, shared by the library and the command line.

Library modules raise these and never import the CLI; the CLI (:mod:`reflexsim.cli`) maps
each class to a one-line message and an exit code in one place (:func:`exit_code`).

::

    ReflexsimError
    ├── ParameterError (ValueError)   a parameter of the wrong type, not finite or out of range
    ├── SimulationError (RuntimeError)  a run that produced a non-finite value or got stuck
    ├── SpiceError (RuntimeError)     ngspice failed on a netlist (spice/runner.py adds
    │                                 SpiceNotFoundError, SpiceConvergenceError)
    ├── FirmwareError                 the firmware could not be built or run
    │   ├── ToolchainError            avr-gcc, avr-libc or the Arduino core is missing
    │   ├── BuildError                the sketch did not compile or link
    │   └── ShimError                 the simavr shim could not be built or loaded
    ├── DeviceError                   a serial device did not answer or went away
    │                                 (device.py adds MalformedLineError, CommandError)
    ├── ProtocolError (ValueError)    a serial line that breaks the protocol
    ├── TraceError (ValueError)       a trace whose data is inconsistent
    ├── RawFileError (ValueError)     an ngspice raw file reflexsim cannot read
    ├── VendorModelError (ValueError) a vendor model file reflexsim cannot use
    ├── UnreadableFileError (ValueError)  an input file that is missing, not a regular file,
    │                                 too big or unreadable (callers name it in their own terms)
    └── UserError                     input the command line rejects (an option, a path)

This module imports nothing from reflexsim, so every module may import it.
"""

from __future__ import annotations

__all__ = [
    "ReflexsimError",
    "ParameterError",
    "SimulationError",
    "SpiceError",
    "FirmwareError",
    "ToolchainError",
    "BuildError",
    "ShimError",
    "DeviceError",
    "ProtocolError",
    "TraceError",
    "RawFileError",
    "VendorModelError",
    "UnreadableFileError",
    "UserError",
    "EXIT_USAGE",
    "EXIT_FAILED",
    "exit_code",
]

#: Exit status of input the user can fix (a bad option, parameter, path or missing tool).
EXIT_USAGE = 2
#: Exit status of work that started and failed (a simulation that could not advance).
EXIT_FAILED = 1


class ReflexsimError(Exception):
    """Base of every error reflexsim raises on purpose (not a bug)."""


class ParameterError(ReflexsimError, ValueError):
    """A parameter value that is of the wrong type, not finite or out of its physical range.

    Parameters
    ----------
    name : str
        Dotted field name, e.g. ``"thermistor.r25_ohm"``.
    value : object
        The offending value.
    message : str
        What is wrong and what is allowed.
    """

    def __init__(self, name: str, value: object, message: str) -> None:
        self.name = name
        self.value = value
        self.message = message
        super().__init__(f"{name} = {value!r}: {message}")

    def with_prefix(self, prefix: str) -> ParameterError:
        """The same error with ``prefix.`` in front of the field name."""
        return ParameterError(f"{prefix}.{self.name}", self.value, self.message)


class SimulationError(ReflexsimError, RuntimeError):
    """A simulation that produced a non-finite value or could not advance.

    Parameters
    ----------
    block : str
        Part whose state went wrong.
    t_s : float
        Simulated time (s).
    message : str
        What happened.
    """

    def __init__(self, block: str, t_s: float, message: str) -> None:
        self.block = block
        self.t_s = t_s
        super().__init__(f"{block} at t = {t_s:.9g} s: {message}")


class SpiceError(ReflexsimError, RuntimeError):
    """ngspice failed on a netlist (the message names the netlist and ngspice's words).

    Parameters
    ----------
    netlist : str
        Name of the netlist.
    message : str
        What ngspice said.
    """

    def __init__(self, netlist: str, message: str) -> None:
        self.netlist = netlist
        super().__init__(f"ngspice failed on {netlist}: {message}")


class FirmwareError(ReflexsimError):
    """The brain's firmware could not be built, loaded or run."""


class ToolchainError(FirmwareError):
    """avr-gcc, avr-libc or the Arduino core is missing."""


class BuildError(FirmwareError):
    """The sketch did not compile or link."""


class ShimError(FirmwareError):
    """The simavr shim could not be built or loaded."""


class DeviceError(ReflexsimError):
    """The device did not answer, went away, or the port could not be opened."""


class ProtocolError(ReflexsimError, ValueError):
    """A line that breaks the protocol (bad checksum, malformed fields)."""


class TraceError(ReflexsimError, ValueError):
    """A trace whose data is inconsistent (shape, time order, non-finite values)."""


class RawFileError(ReflexsimError, ValueError):
    """A raw file that reflexsim cannot read (complex data, truncated, unknown layout)."""


class VendorModelError(ReflexsimError, ValueError):
    """A vendor model file reflexsim cannot use; the message names the file, the line (where
    there is one) and what to change."""


class UnreadableFileError(ReflexsimError, ValueError):
    """An input file that cannot be read as one (:func:`reflexsim.files.read_regular_file`).

    Attributes
    ----------
    path : str
        The file.
    reason : str
        What is wrong, a phrase to follow the file's name ("file not found", "is a
        directory, expected a TOML file", ...).
    kind : str
        ``"missing"``, ``"directory"``, ``"special"`` (a FIFO, socket or device),
        ``"too_big"`` or ``"unreadable"``, for a caller that words some cases its own way.
    size : int or None
        Its size in bytes when it is too big, else ``None``.
    strerror : str or None
        The operating system's message when it is missing or unreadable.
    """

    def __init__(self, path: str, reason: str, kind: str, *, size: int | None = None,
                 strerror: str | None = None) -> None:
        super().__init__(f"{path}: {reason}")
        self.path, self.reason, self.kind = path, reason, kind
        self.size, self.strerror = size, strerror


class UserError(ReflexsimError):
    """Input the command line rejects (an option, a path, a combination); one line, exit 2."""


def exit_code(exc: ReflexsimError) -> int:
    """The command line's exit status for ``exc``.

    :data:`EXIT_FAILED` for a simulation that failed once started, :data:`EXIT_USAGE` for
    everything the user can fix (input, paths, a missing or failing external tool).
    """
    return EXIT_FAILED if isinstance(exc, SimulationError) else EXIT_USAGE

"""Exceptions of spiralctl: one small hierarchy.

Every error a user can cause (bad input, a broken aircraft file, a turn
that cannot be trimmed) is a :class:`SpiralctlError`; the command line
prints its message on one line and exits with code 2.
"""

__all__ = [
    "SpiralctlError",
    "InputError",
    "AircraftFileError",
    "TrimError",
    "StallError",
    "NumericalError",
    "ResourceError",
]


class SpiralctlError(Exception):
    """Base class of every error spiralctl raises on purpose."""


class InputError(SpiralctlError, ValueError, TypeError):
    """A bad argument: a wrong type, or a value out of range (speed, bank, tolerance, ...).

    Both a :class:`ValueError` and a :class:`TypeError`, so that
    ``except ValueError`` and ``except TypeError`` catch it as they would
    the built-in errors.
    """


class ResourceError(SpiralctlError, MemoryError):
    """The machine's limits (memory, address space, threads) are too small for the request."""


class AircraftFileError(SpiralctlError):
    """An aircraft data file that cannot be read: it names file, key and reason."""


class TrimError(SpiralctlError):
    """No equilibrium gliding turn was found for the requested condition."""


class StallError(TrimError):
    """The gliding turn exists only at or above the stall angle of attack."""


class NumericalError(SpiralctlError):
    """A numerical method failed (integration step-size collapse, ...)."""

"""The exceptions sphygmo raises. Each carries the Rust library's own message (``str(e)``).

``SphygmoError`` is the base of all of them. Bad input is a ``ValueError`` too (``NetworkError``, ``ParameterError``,
``ConfigError``, ``AnalysisError``); a run or a library that cannot be made is a ``RuntimeError`` too
(``SolverError``, ``LibraryError``, ``EstimationError``), so ``except ValueError`` catches what the caller can fix by
changing the arguments.
"""

from __future__ import annotations

__all__ = [
    "SphygmoError",
    "NetworkError",
    "ParameterError",
    "ConfigError",
    "AnalysisError",
    "SolverError",
    "LibraryError",
    "EstimationError",
]


class SphygmoError(Exception):
    """Any error reported by sphygmo."""


class NetworkError(SphygmoError, ValueError):
    """A network description that does not parse or validate (every problem is listed, naming the element and
    field), or an openBF configuration that cannot be converted."""


class ParameterError(SphygmoError, ValueError):
    """An unknown parameter, or a value outside its allowed range (the message gives the range and unit)."""


class ConfigError(SphygmoError, ValueError):
    """A run or build option that is not valid (friction, wall, beats, tolerance, CFL, probes, grid, shards...)."""


class AnalysisError(SphygmoError, ValueError):
    """A waveform that cannot be analysed: too short, not finite, of unequal lengths, not in mmHg, no beats..."""


class SolverError(SphygmoError, RuntimeError):
    """A run that diverged, did not reach its periodic steady state, or gave a physically implausible result."""


class LibraryError(SphygmoError, RuntimeError):
    """A library that cannot be read, built, resumed or merged."""


class EstimationError(SphygmoError, RuntimeError):
    """An estimate that cannot be made from this library and pulse."""

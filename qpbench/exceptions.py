"""Domain exceptions: every error qpbench raises on bad input derives from :class:`QPBenchError`."""

from __future__ import annotations


class QPBenchError(Exception):
    """Base class of all qpbench errors (the CLI prints these without a traceback)."""


class ProblemError(QPBenchError):
    """A quadratic program is malformed.

    Parameters
    ----------
    field :
        Name of the offending field (``"P"``, ``"lb"``, ``"blocks"``, ...).
    message :
        What is wrong, including the expected shape where relevant.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.detail = message
        super().__init__(f"{field}: {message}")


class ProblemFileError(QPBenchError):
    """A problem file cannot be read (missing, not an ``.npz``, missing keys)."""


class ProblemNotFound(QPBenchError):
    """No problem of that identifier in the suite."""


class SolverNotFound(QPBenchError):
    """No solver of that name is registered or installed."""


class ProfileNotFound(QPBenchError, KeyError):
    """No tolerance profile of that name (a ``KeyError`` too: ``PROFILES["medium"]`` raises it)."""

    def __str__(self) -> str:  # the message, not KeyError's quoted repr of it
        return str(self.args[0]) if self.args else ""


class ModelError(QPBenchError):
    """Bad input to a robot model (wrong number of joints, unknown frame, ...)."""


class ScenarioError(QPBenchError):
    """Bad scenario or simulation parameters."""


class ResultsError(QPBenchError):
    """A results directory cannot be read or resumed."""


class SuiteError(QPBenchError):
    """A registered suite's builder fails or returns something other than a list of QPs."""

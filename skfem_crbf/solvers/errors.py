"""The solvers' exceptions, in one place for every solver and integrator."""
from __future__ import annotations


class StaticSolveError(RuntimeError):
    """Newton failed; ``p`` and ``load_factor`` are the last converged state."""

    def __init__(self, message, p=None, load_factor=0.0):
        super().__init__(message)
        self.p = p
        self.load_factor = load_factor


class StepFailure(RuntimeError):
    """A time step could not be completed; the integrator state is the last accepted one.

    Integrators raise it (or a subclass); :func:`~skfem_crbf.solvers.dynamic.simulate`
    turns it into an :class:`IntegrationError` carrying the samples so far.
    """


class RotationSingularityError(StepFailure):
    """Rotation parameters reached (the neighbourhood of) their singularity."""


class IntegrationError(RuntimeError):
    """The integration stopped; ``result`` holds the samples up to the failure."""

    def __init__(self, message: str, result):
        super().__init__(message)
        self.result = result

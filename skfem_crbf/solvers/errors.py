"""The solvers' exceptions, in one place for every solver and integrator."""
from __future__ import annotations


class StaticSolveError(RuntimeError):
    """Newton failed; ``p`` and ``load_factor`` are the last converged state.

    Where load stepping gave up, ``limit_point`` is the load factor at which
    the tangent's smallest eigenvalue extrapolates to zero (None if it does
    not fall there) and ``inverted`` the elements of the last trial state
    rejected for det F <= 0 (None if none was).
    """

    def __init__(self, message, p=None, load_factor=0.0, limit_point=None, inverted=None):
        super().__init__(message)
        self.p = p
        self.load_factor = load_factor
        self.limit_point = limit_point
        self.inverted = inverted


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


def newton_failure(t: float, h: float, h_min: float) -> StepFailure:
    """Generalized-alpha's Newton iterations fail even at the smallest step."""
    return StepFailure(f"generalized-alpha: Newton iterations do not converge at t = {t:.6g} s "
                       f"even with step {h:.3g} s (smallest allowed {h_min:.3g} s)")


def nonfinite_forces(t: float) -> StepFailure:
    """St. Venant-Kirchhoff forces are polynomial: NaN from a finite state means corrupted input."""
    return StepFailure(f"generalized-alpha: non-finite generalized forces at t = {t:.6g} s "
                       "from a finite state (NaN or inf in the model data or loads)")

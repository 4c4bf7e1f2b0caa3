"""LINBEAM18: the gradient-deficient linear spatial beam (paper Eq. 20-22)."""
from .base import ElementLineBeam


class ElementLineLINBEAM18(ElementLineBeam):
    """Linear along x, linear in y and z.

    Nodal coordinates ``e^k = [r, r_y, r_z]`` (9 per node with
    ``ElementVector(..., 3)``).  Shape functions (Eq. 22):
    ``S1 = 1 - xi``, ``S2 = y (1 - xi)``, ``S3 = z (1 - xi)``,
    ``S4 = xi``, ``S5 = y xi``, ``S6 = z xi``.
    """

    dofnames = ["r", "r_y", "r_z"]
    axial = ("linear", "linear", "linear")
    section = ("1", "y", "z")
    maxdeg = 1

"""ANCF24: the fully parameterized spatial ANCF beam (paper Eq. 3-5)."""
from .base import ElementLineBeam


class ElementLineANCF24(ElementLineBeam):
    """Cubic Hermite along x, linear in y and z.

    Nodal coordinates ``e^k = [r, r_x, r_y, r_z]`` (12 per node with
    ``ElementVector(..., 3)``).  Shape functions (Eq. 5):
    ``S1 = 1 - 3 xi^2 + 2 xi^3``, ``S2 = l (xi - 2 xi^2 + xi^3)``,
    ``S3 = y (1 - xi)``, ``S4 = z (1 - xi)``, ``S5 = 3 xi^2 - 2 xi^3``,
    ``S6 = l (xi^3 - xi^2)``, ``S7 = y xi``, ``S8 = z xi``.
    """

    dofnames = ["r", "r_x", "r_y", "r_z"]
    axial = ("hermite_value", "hermite_slope", "linear", "linear")
    section = ("1", "1", "y", "z")
    maxdeg = 3

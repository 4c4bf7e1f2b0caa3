"""St. Venant-Kirchhoff material: D (paper Eq. A.1) and the ECM split D = D0 + Dv."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics.checks import check_positive, check_real

#: Voigt order used throughout: xx, yy, zz, 2xy, 2xz, 2yz (paper Eq. 25).
VOIGT_PAIRS = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))

MODELS = ("gcm", "ecm")

#: Young's modulus and density a material may have (in any consistent units): far
#: beyond, products with squared strains of a Newton iterate leave the floating-point
#: range and a solver can stop on round-off instead of an equilibrium
MODULUS_RANGE = (1e-100, 1e100)


@dataclass(frozen=True)
class Material:
    """Linear elastic isotropic material.

    Parameters
    ----------
    E
        Young's modulus in Pa, in [1e-100, 1e100] (:data:`MODULUS_RANGE`).
    nu
        Poisson ratio, in (-1, 0.5).
    rho
        Density in kg/m^3: 0 or in [1e-100, 1e100] (only needed for mass and gravity).
    """

    E: float
    nu: float
    rho: float = 0.0

    def __post_init__(self):
        for name in ("E", "nu", "rho"):
            check_real(getattr(self, name), f"Material: {name}")
        lo, hi = MODULUS_RANGE
        if self.E <= 0:
            raise ValueError(f"Material: Young's modulus E must be > 0, got {self.E}")
        if not lo <= self.E <= hi:
            raise ValueError(f"Material: Young's modulus E must lie between {lo:g} and {hi:g} "
                             f"(choose units that bring it nearer 1), got {self.E}")
        if not -1.0 < self.nu < 0.5:
            raise ValueError(f"Material: Poisson ratio nu must lie in (-1, 0.5), got {self.nu}")
        if self.rho < 0:
            raise ValueError(f"Material: density rho must be >= 0, got {self.rho}")
        if self.rho != 0 and not lo <= self.rho <= hi:
            raise ValueError(f"Material: density rho must be 0 or lie between {lo:g} and {hi:g}, got {self.rho}")

    @property
    def lam(self) -> float:
        """First Lame parameter."""
        return self.E * self.nu / ((1 + self.nu) * (1 - 2 * self.nu))

    @property
    def mu(self) -> float:
        """Shear modulus G."""
        return self.E / (2 * (1 + self.nu))

    def D(self) -> np.ndarray:
        """Elasticity matrix in Voigt notation with engineering shear (Eq. A.1)."""
        lam, mu = self.lam, self.mu
        d = lam + 2 * mu  # as lam plus the 2 mu added on the diagonal
        return np.array([[d, lam, lam, 0.0, 0.0, 0.0], [lam, d, lam, 0.0, 0.0, 0.0], [lam, lam, d, 0.0, 0.0, 0.0],
                         [0.0, 0.0, 0.0, mu, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, mu, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, mu]])


def ecm_split(material: Material, k2: float = 5 / 6, k3: float = 5 / 6):
    """Split D into D0 (volume) and Dv (centreline) for the ECM (Eq. 26, Appendix).

    ``D0 = diag(E, E, E, k2 G, k3 G, G)`` holds no Poisson coupling;
    ``Dv`` is the normal-strain block of D minus ``E I3`` with zero shear
    rows and columns.

    Parameters
    ----------
    material
        The material.
    k2, k3
        Shear correction factors of the xy and xz shear strains.  The
        default 5/6 reproduces the paper's tables (Cowper's value does not).

    Returns
    -------
    D0, Dv : ndarray
        Two (6, 6) matrices.
    """
    if not isinstance(material, Material):
        raise ValueError(f"ecm_split needs a Material, got {material!r}")
    for name, k in (("k2", k2), ("k3", k3)):
        check_positive(k, f"shear correction factor {name}", high=1e3)
    G = material.mu
    D0 = np.diag([material.E, material.E, material.E, k2 * G, k3 * G, G])
    Dv = np.zeros((6, 6))
    Dv[:3, :3] = material.D()[:3, :3] - material.E * np.eye(3)
    return D0, Dv

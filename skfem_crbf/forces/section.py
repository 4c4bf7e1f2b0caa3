"""Beams given by section properties (EA, GA, EI, GJ, rho A, rho I), mapped to the continuum elements.

Multibody codes describe a beam by its section stiffnesses and inertias
(Exudyn's ``BeamSection``, Simo & Vu-Quoc's benchmarks).  The continuum
elements need a rectangular W x H section and a :class:`Material`.
:func:`continuum_section` chooses them so that the elements' own linear
stiffnesses, not the textbook formulas, equal the given ones:

* ``rho A``, ``EA`` and the two bending stiffnesses exactly;
* ``GA`` exactly when the Poisson ratio it implies lies in the valid range
  (otherwise the ECM's shear factor takes up the rest, the GCM reports the
  mismatch);
* ``GJ`` cannot be chosen: a linear cross-section field twists with
  ``G (k2 Iy + k3 Iz)`` (ECM) or ``G (Iy + Iz)`` (GCM), no warping;
* ``rho Iy``, ``rho Iz`` independently of ``rho A`` by the section mass rule
  (:func:`section_mass_scale`, ``BeamModel(rotary_inertia=...)``).

Axes as in :func:`~skfem_crbf.kinematics.geometry.straight_beam`: the width W
runs along the section's y axis (d2), the height H along z (d3), and

    Iy = int z^2 dA = W H^3 / 12,     Iz = int y^2 dA = H W^3 / 12.

See ``docs/theory.md``, "Beams given by section properties".
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..kinematics.checks import check_positive, check_real
from .material import MODELS, Material

#: largest Poisson ratio the mapping uses: beyond it the volumetric stiffness
#: lambda ~ 1 / (1 - 2 nu) locks the GCM and stiffens the ECM's centreline term
NU_MAX = 0.45
#: the ECM's shear correction factor of the paper's tables (``ecm_split``)
ECM_SHEAR_FACTOR = 5 / 6

_STIFFNESS = ("EA", "GA", "EIy", "EIz", "GJ")


@dataclass(frozen=True)
class BeamSection:
    """Section properties of a beam, as in multibody codes.

    Parameters
    ----------
    EA
        Axial stiffness (N).
    GA
        Shear stiffness (N), the same for both transverse directions; it
        includes any shear correction factor (it is ``k G A``).
    EIy, EIz
        Bending stiffnesses (N m^2) about the section's y axis (bending in
        the x-z plane, ``E int z^2 dA``) and about z (``E int y^2 dA``).
    GJ
        Torsional stiffness (N m^2).
    rhoA
        Mass per length (kg/m); 0 for a massless (static) beam.
    rhoIy, rhoIz
        Rotary inertias per length (kg m) about y (``int rho z^2 dA``) and z;
        None: those of a homogeneous section, ``rhoA EIy / EA``.
    """

    EA: float
    GA: float
    EIy: float
    EIz: float
    GJ: float
    rhoA: float
    rhoIy: float | None = None
    rhoIz: float | None = None

    def __post_init__(self):
        for name in _STIFFNESS:
            object.__setattr__(self, name, check_positive(getattr(self, name), f"BeamSection: {name}"))
        object.__setattr__(self, "rhoA", check_real(self.rhoA, "BeamSection: rhoA", low=0.0))
        for name in ("rhoIy", "rhoIz"):
            value = getattr(self, name)
            if value is None:
                continue
            value = check_positive(value, f"BeamSection: {name}")
            if self.rhoA == 0:
                raise ValueError(f"BeamSection: {name} needs a positive rhoA (a massless section has no rotary inertia)")
            object.__setattr__(self, name, value)

    @property
    def rotary_inertia(self) -> tuple[float, float]:
        """``(rhoIy, rhoIz)`` in kg m, those of a homogeneous section where not given."""
        hy = self.rhoA * self.EIy / self.EA
        hz = self.rhoA * self.EIz / self.EA
        return (hy if self.rhoIy is None else self.rhoIy, hz if self.rhoIz is None else self.rhoIz)


@dataclass(frozen=True)
class ContinuumSection:
    """A rectangular section and material that carry a :class:`BeamSection` on the continuum elements.

    Attributes
    ----------
    width, height
        Section size along y (W) and z (H), in m.
    material
        Young's modulus, Poisson ratio and density.
    model
        ``'ecm'`` or ``'gcm'``, the elastic model the choice is made for.
    k
        The shear correction factor to use as ``k2 = k3`` (ECM; 1 for the GCM,
        which has none).
    rotary_inertia
        ``(rhoIy, rhoIz)`` in kg m, for ``BeamModel(rotary_inertia=...)``.
    rotary_inertia_scale
        ``(sy, sz)``: those over the homogeneous section's ``rho W H^3 / 12``,
        ``rho H W^3 / 12``.
    mismatches
        What could not be matched: the model's value over the section's, by
        name (``'GJ'`` always, ``'GA'`` if the Poisson ratio had to be limited).
    """

    width: float
    height: float
    material: Material
    model: str
    k: float
    rotary_inertia: tuple
    rotary_inertia_scale: tuple
    mismatches: dict = field(default_factory=dict)


def gcm_bending_factor(nu: float) -> float:
    """Bending stiffness of the GCM over ``E I``: ``(1 - nu) / ((1 + nu) (1 - 2 nu))``.

    A linear cross-section field keeps the transverse strains uniform over
    the section, so the part of the axial strain that varies over it (the
    bending strain) meets ``lambda + 2 G`` instead of E (Poisson locking).
    """
    return (1 - nu) / ((1 + nu) * (1 - 2 * nu))


def continuum_section(section: BeamSection, model: str = "ecm",
                      k: float | None = None) -> ContinuumSection:
    """Rectangular section and material whose element stiffnesses are those of ``section``.

    ECM (``D0 = diag(E, E, E, k G, k G, G)``): ``EA = E W H``,
    ``EIy = E W H^3 / 12``, ``EIz = E H W^3 / 12``, ``GA = k G W H``, so

        H = sqrt(12 EIy / EA),  W = sqrt(12 EIz / EA),  E = EA / (W H),

    and, by default (``k=None``), ``nu = 0`` with ``k = 2 GA / EA``: without a
    Poisson ratio the transverse normal strains do not couple to the axial
    one, so sections that cannot contract (the rigid sections of the CRBF
    elements and nodes) meet E too.  With a Poisson ratio they would meet
    ``lambda + 2 G``, :func:`gcm_bending_factor` times E, in the axial
    direction: 1.75 EA for the flying spaghetti's ``GA = EA``.  A given
    ``k`` instead keeps that factor and takes ``nu = k EA / (2 GA) - 1``
    (right for the elements whose sections deform, ANCF24 and LINBEAM18).

    GCM (full D, no shear factor): ``nu = EA / (2 GA) - 1`` and the bending
    stiffnesses divided by :func:`gcm_bending_factor` of that nu before the
    square roots (the linear section field's Poisson locking); rigid
    sections then meet that factor in the axial direction as well
    (``beam_model_from_section`` warns).  ``nu > -1`` always holds; where
    ``nu > NU_MAX`` (a shear stiffness below about ``k EA / 2.9``) nu is set
    to NU_MAX and the ECM takes the factor ``k = GA / (G W H)`` instead (GA
    still exact), while the GCM's GA is reported in ``mismatches``.
    ``rho = rhoA / (W H)``.

    Parameters
    ----------
    section
        The section properties.
    model
        ``'ecm'`` (default) or ``'gcm'``.
    k
        ECM shear correction factor to keep, with the Poisson ratio it
        implies (None: ``nu = 0`` and ``k = 2 GA / EA``); ignored by the GCM.
    """
    if not isinstance(section, BeamSection):
        raise ValueError(f"section must be a BeamSection, got {type(section).__name__}")
    if model not in MODELS:
        raise ValueError(f"unknown elastic model {model!r}; choose from {', '.join(MODELS)}")
    if model == "ecm" and k is None:  # no Poisson ratio: k G A = GA with G = E / 2
        k = 2 * section.GA / section.EA
        nu = 0.0
    else:
        k = check_positive(k, "shear correction factor k", high=1e3) if model == "ecm" else 1.0
        nu = k * section.EA / (2 * section.GA) - 1
    limited = nu > NU_MAX
    nu = min(nu, NU_MAX)
    f = gcm_bending_factor(nu) if model == "gcm" else 1.0
    height = float(np.sqrt(12 * section.EIy / (f * section.EA)))
    width = float(np.sqrt(12 * section.EIz / (f * section.EA)))
    area = width * height
    E = section.EA / area
    material = Material(E, nu, section.rhoA / area)
    G = material.mu
    mismatches = {}
    if limited and model == "ecm":
        k = section.GA / (G * area)
    elif limited:
        mismatches["GA"] = G * area / section.GA
    Iy, Iz = width * height**3 / 12, height * width**3 / 12
    mismatches["GJ"] = G * k * (Iy + Iz) / section.GJ
    rotary = section.rotary_inertia
    hom = (material.rho * Iy, material.rho * Iz)
    scale = tuple(float(r / h) if h > 0 else 1.0 for r, h in zip(rotary, hom))
    return ContinuumSection(width, height, material, model, float(k), tuple(map(float, rotary)),
                            scale, mismatches)


def check_rotary_inertia(rotary_inertia, material: Material):
    """``rotary_inertia`` as ``(rhoIy, rhoIz)`` floats > 0, or None (the homogeneous section)."""
    if rotary_inertia is None:
        return None
    if not isinstance(rotary_inertia, (tuple, list, np.ndarray)) or len(rotary_inertia) != 2:
        raise ValueError(f"rotary_inertia must be two numbers (rhoIy, rhoIz) in kg m, got {rotary_inertia!r}")
    if not material.rho > 0:
        raise ValueError("rotary_inertia needs a positive density: give Material(..., rho=...)")
    return tuple(check_positive(v, f"rotary_inertia {n}") for v, n in zip(rotary_inertia, ("rhoIy", "rhoIz")))


def section_mass_scale(elem, width: float, height: float, rho: float, rotary_inertia) -> np.ndarray | None:
    """Factor of each local shape function in the section mass rule, or None (homogeneous).

    With ``S_a = phi_a(x) c_a(y, z)``, ``c_a`` in {1, y, z}, the mass
    ``int rho S^T S dV`` of a straight beam is ``rho A`` on the position
    functions, ``rho Iz`` on the y functions and ``rho Iy`` on the z functions
    (``int y dA = int y z dA = 0``).  Scaling the y functions by
    ``sqrt(rhoIz / (rho Iz))`` and the z functions by ``sqrt(rhoIy / (rho Iy))``
    in the mass only, ``M' = diag(s) M diag(s)``, gives the requested rotary
    inertias, leaves ``rho A`` and the centreline's mass untouched, and keeps
    M positive definite for any geometry (a congruence).

    Returns
    -------
    s : ndarray (nsh,) or None
    """
    if rotary_inertia is None:
        return None
    rho_iy, rho_iz = rotary_inertia
    sy = np.sqrt(rho_iy / (rho * width * height**3 / 12))
    sz = np.sqrt(rho_iz / (rho * height * width**3 / 12))
    factor = {"1": 1.0, "y": sz, "z": sy}
    return np.array([factor[c] for _, c in elem.local_functions()])

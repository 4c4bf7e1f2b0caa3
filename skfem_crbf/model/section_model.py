"""A straight beam model from section properties (:class:`~skfem_crbf.forces.section.BeamSection`)."""
from __future__ import annotations

import warnings

from ..elements.registry import element_spec
from ..forces.section import BeamSection, continuum_section, gcm_bending_factor
from ..kinematics.geometry import straight_beam
from .beam import BeamModel


def beam_model_from_section(section: BeamSection, length: float, n_elements: int,
                            element: str = "ancf24", model: str = "ecm", k: float | None = None,
                            origin=(0.0, 0.0, 0.0), direction=(1.0, 0.0, 0.0),
                            normal=(0.0, 1.0, 0.0), nodes=None, **model_options) -> BeamModel:
    """A straight :class:`BeamModel` whose stiffness and mass are those of ``section``.

    The rectangular section and the material come from
    :func:`~skfem_crbf.forces.section.continuum_section` (call it for what
    could not be matched: torsion, and GA where the Poisson ratio had to be
    limited); the rotary inertias are set by the section mass rule.

    Parameters
    ----------
    section
        Section properties.
    length, n_elements, origin, direction, normal, nodes
        As in :func:`~skfem_crbf.kinematics.geometry.straight_beam` (``normal``
        is the section's y axis, the axis of ``EIy`` and ``rhoIy``).
    element, model
        Element name and elastic model (``'ecm'`` default, or ``'gcm'``).
    k
        ECM shear correction factor (see ``continuum_section``; None: no
        Poisson ratio, ``k = 2 GA / EA``, right for every element); the model
        gets ``k2 = k3 = k``.
    model_options
        Further :class:`BeamModel` options (``rotation``, ``integration``,
        quadrature, ...), but not ``k2``, ``k3`` or ``rotary_inertia``, which
        the section sets.
    """
    taken = sorted({"k2", "k3", "rotary_inertia", "material"} & set(model_options))
    if taken:
        raise ValueError(f"beam_model_from_section sets {', '.join(taken)} from the section; "
                         "give the shear factor as k and the rotary inertia in the BeamSection")
    cs = continuum_section(section, model, k)
    check_rigid_sections(element, cs.material, model, "beam_model_from_section")  # names our caller
    beam = straight_beam(length, n_elements, cs.width, cs.height, origin=origin, direction=direction,
                         normal=normal, nodes=nodes)
    # always the section's values: the GCM's section differs from the homogeneous one the BeamSection means
    rotary = cs.rotary_inertia if section.rhoA > 0 else None
    return BeamModel(beam, element, cs.material, model, k2=cs.k, k3=cs.k, rotary_inertia=rotary,
                     **model_options)


def check_rigid_sections(element: str, material, model: str, who: str, stacklevel: int = 2) -> None:
    """Warn where a section-property beam gives rigid sections (CRBF elements) a Poisson ratio.

    A section that cannot contract meets ``(1 - nu) / ((1 + nu)(1 - 2 nu))`` times E in the axial
    direction, not the section's EA (:func:`~skfem_crbf.forces.section.continuum_section`).
    ``stacklevel`` as :func:`warnings.warn`'s, counted from the caller: 2 names the caller's caller.
    """
    f = gcm_bending_factor(material.nu)
    if element_spec(element).has_rotation and abs(f - 1.0) > 1e-6:
        warnings.warn(f"{who}: the rigid sections of {element} meet {f:.4g} EA in the axial direction with "
                      f"nu = {material.nu:.4g}" + (" (the GCM needs that nu for GA)" if model == "gcm" else "")
                      + "; use the ECM with k=None (nu = 0) for the section's EA", RuntimeWarning,
                      stacklevel=stacklevel + 1)

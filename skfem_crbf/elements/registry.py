"""The element registry: one record per element = a parent basis + a nodal coordinate map.

Every command, study, benchmark and test that loops over "all elements"
reads this registry, so a sixth element on an existing parent is one
:class:`ElementSpec` passed to :func:`register_element`::

    register_element(ElementSpec("crbf18rv", "ancf24", crbf18_map, "CRBF18 (rotation vector)",
                                 default_rotation="rotation_vector"))
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..kinematics.maps import NodalMap, PARENT_KINDS, crbf12_map, crbf14_map, crbf18_map, identity_map
from . import PARENTS


@dataclass(frozen=True)
class ElementSpec:
    """What the package knows of one element.

    Parameters
    ----------
    name
        The key users type (``'crbf18'``, CLI ``--element crbf18``).
    parent
        Parent ANCF basis: ``'ancf24'`` or ``'linbeam18'``.
    map_factory
        ``map_factory(rotation) -> NodalMap`` on that parent (the rotation
        argument is ignored by maps without rotation parameters).
    display_name
        Name in tables and charts (``'ANCF/CRBF18'``).
    paper_label
        The element's label in the paper's Tables 2-7, or None for an
        element the paper does not have.
    probes, static_probes
        The advisor's probe meshes on the pendulum and the cantilever.
    quick_meshes, convergence_meshes
        Meshes of the quick and the full pendulum convergence study.
    default_rotation
        Rotation parametrisation of its nodes, or None without rotation
        parameters.
    """

    name: str
    parent: str
    map_factory: Callable[[str], NodalMap]
    display_name: str
    paper_label: str | None = None
    probes: tuple = (6, 12, 18)
    static_probes: tuple = (8, 16)
    quick_meshes: tuple = (5, 15, 25)
    convergence_meshes: tuple = (1, 5, 15, 25, 35)
    default_rotation: str | None = "euler_xyz"

    def __post_init__(self):
        if self.parent not in PARENTS or self.parent not in PARENT_KINDS:
            raise ValueError(f"element {self.name!r}: unknown parent {self.parent!r}; "
                             f"choose from {', '.join(PARENTS)}")

    @property
    def has_rotation(self) -> bool:
        """True if its nodes carry rotation parameters (CRBF nodes)."""
        return self.default_rotation is not None

    def nodal_map(self, rotation: str | None = None) -> NodalMap:
        """The element's nodal map (default rotation unless ``rotation`` is given)."""
        m = self.map_factory(rotation or self.default_rotation or "euler_xyz")
        if m.parent != self.parent:
            raise ValueError(f"element {self.name!r}: its map is on {m.parent!r}, not {self.parent!r}")
        return m


def _identity(parent):
    return lambda rotation="euler_xyz": identity_map(parent)


#: name -> ElementSpec, in the paper's order
ELEMENTS: dict[str, ElementSpec] = {}


def register_element(spec: ElementSpec, replace: bool = False) -> ElementSpec:
    """Add an element to the registry (every command and study then offers it)."""
    if spec.name in ELEMENTS and not replace:
        raise ValueError(f"element {spec.name!r} is registered already (replace=True to redefine it)")
    spec.nodal_map()  # fail here, not in the middle of a study
    ELEMENTS[spec.name] = spec
    return spec


def unregister_element(name: str) -> None:
    """Remove an element (for throw-away elements of tests and experiments)."""
    element_spec(name)
    del ELEMENTS[name]


def element_spec(name: str) -> ElementSpec:
    """The record of a named element, with a clear error for an unknown one."""
    try:
        return ELEMENTS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown element {name!r}; choose from {', '.join(ELEMENTS)}") from None


def element_map(element: str, rotation: str | None = None) -> NodalMap:
    """The nodal map of a named element (``ancf24``, ``crbf18``, ...)."""
    return element_spec(element).nodal_map(rotation)


def paper_label(element: str) -> str | None:
    """The element's label in the paper's tables (None if the paper has no such element)."""
    return element_spec(element).paper_label


def element_for_paper_label(label: str) -> str:
    """Our element name for a label of the paper's tables."""
    for spec in ELEMENTS.values():
        if spec.paper_label == label:
            return spec.name
    raise ValueError(f"no registered element has the paper label {label!r}")


for _spec in (
    ElementSpec("ancf24", "ancf24", _identity("ancf24"), "ANCF24", "ANCF24",
                quick_meshes=(1, 5, 15, 25), default_rotation=None),
    ElementSpec("crbf18", "ancf24", crbf18_map, "ANCF/CRBF18", "ANCF/CRBF18"),
    ElementSpec("crbf14", "ancf24", crbf14_map, "ANCF/CRBF14", "ANCF/CRBF14"),
    ElementSpec("linbeam18", "linbeam18", _identity("linbeam18"), "LINBEAM18", "LINBEAM18",
                probes=(12, 24, 36), quick_meshes=(15, 35, 95),
                convergence_meshes=(5, 15, 35, 65, 95), default_rotation=None),
    ElementSpec("crbf12", "linbeam18", crbf12_map, "CRBF12", "CRBF12", probes=(12, 24, 36),
                quick_meshes=(15, 35, 95), convergence_meshes=(5, 15, 35, 65, 95)),
):
    register_element(_spec)

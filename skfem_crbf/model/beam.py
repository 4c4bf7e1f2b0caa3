"""A beam model: parent basis + nodal maps + material + quadrature.

:class:`BeamModel` answers what solvers ask (internal force and tangent in
reduced coordinates, the mass, loads) without the solver knowing which of
the five elements it runs.  Forces, tangents and mass are computed once in
ANCF coordinates by :mod:`skfem_crbf.forces.kernels` and mapped through the nodal
maps (Q_p = B^T Q_e, K_p = B^T K_e B + geometric term, M_p = B^T M B).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import CellBasis

from .assembly import assembler, vector_numbering
from ..elements import PARENTS
from ..kinematics.geometry import Beam
from ..forces import gram
from ..forces.kernels import internal_forces, strain_energy, consistent_mass, body_force
from ..kinematics.layout import NodalLayout
from ..kinematics.lru import LRUCache
from ..elements.registry import element_spec
from ..forces.integration import INTEGRATIONS, energy_rules, selective_correction
from ..kinematics.checks import check_positive
from ..forces.material import Material, MODELS, ecm_split
from ..forces.section import check_rotary_inertia, section_mass_scale
from .reduced import ReducedMap, node_blocks_of, split_node_local
from .step_data import compiled_by
from ..forces.quadrature import (DEFAULT_AXIAL_POINTS, DEFAULT_SECTION_POINTS, axial_intorder,
                                 centerline_rule, check_rule_points, class_rule, element_classes,
                                 section_rule, translation_coefficients)
from ..kinematics.joints import check_joints, joint_ties
from .free_bodies import FreeBodyNodes
from .selection import select_dofs, select_nodes


#: element masses of recently built models (read-only, shared by models of equal rule, classes and density)
_MASS_CACHE = LRUCache(8)
#: gravity forces of recently built models (read-only; each model gets a copy)
_GRAVITY_CACHE = LRUCache(16)
#: larger mass arrays and gravity forces are computed afresh (an entry would hold as much memory as the model)
MASS_CACHE_BYTES = 2 ** 21
GRAVITY_CACHE_BYTES = 2 ** 18


def clear_cache() -> None:
    """Forget every cached element mass and gravity force (for tests and memory)."""
    _MASS_CACHE.clear()
    _GRAVITY_CACHE.clear()


class BeamModel:
    """A beam discretised with one of the paper's elements.

    Parameters
    ----------
    beam
        Geometry (:func:`~skfem_crbf.kinematics.geometry.straight_beam`, ``arc_beam``).
    element
        ``'ancf24'``, ``'crbf18'``, ``'crbf14'``, ``'linbeam18'`` or ``'crbf12'``.
    material
        :class:`~skfem_crbf.forces.material.Material`.
    model
        ``'ecm'`` (default: enhanced continuum mechanics, Eq. 26, free of
        Poisson locking) or ``'gcm'`` (general continuum mechanics, Eq. 25,
        too stiff in bending where nu != 0: see docs/validation.md).
    maps
        Optional list of one :class:`~skfem_crbf.kinematics.maps.NodalMap` per node
        (mixed meshes); overrides ``element``'s map but must share its parent.
    rotation
        Rotation parametrisation of the CRBF maps (default: the element's
        ``default_rotation`` in the registry, ``'euler_xyz'`` for the paper's).
    k2, k3
        ECM shear correction factors (default 5/6).
    axial_points, section_points, centerline_points
        Gauss points along x (default 5 for ANCF24, 3 for LINBEAM18), over
        the section (default 3 x 3) and along the ECM centreline (default:
        ``axial_points``).
    integration
        ``'full'`` (default: the paper's rules, Tables 2-5) or
        ``'selective'``: each strain group on the rule that does not lock
        (transverse normal and in-section shear at the nodes, transverse
        shear of the linear parents at mid-element; see
        :mod:`skfem_crbf.forces.integration`).  It costs nothing per
        evaluation: the Gram form integrates any set of rules once.
    joints
        :class:`~skfem_crbf.kinematics.joints.Joint` list: nodes (of members
        made by ``join_beams``) that share coordinates (eliminated).
    rotation_frame
        ``'reference'`` (default): CRBF rotation parameters measure each
        node's rotation from its own reference section (zero at the
        start, the Euler singularity 90 degrees of rotation away for any
        beam orientation); ``'global'``: from the global axes, as in the
        paper (identical for beams along X).
    kernel
        ``'gram'`` (default): forces and tangents from the energy's quadratic
        form in the Gram matrix of the nodal vectors, integrated once
        (:mod:`skfem_crbf.forces.gram`; its cost does not depend on the
        quadrature); ``'points'``: point-by-point integration
        (:mod:`skfem_crbf.forces.kernels`).  Both give the same numbers to round-off.
    rotary_inertia
        ``(rhoIy, rhoIz)`` in kg m: rotary inertias per length set apart from
        ``rho A`` by the section mass rule (:mod:`skfem_crbf.forces.section`);
        None (default): those of the homogeneous section.
    free_bodies
        :func:`~skfem_crbf.model.free_bodies.free_body` list: rigid bodies on nodes of
        their own (body i on node ``beam.nnodes + i``, for joints), as ``model.free_bodies``.
    """

    def __init__(self, beam: Beam, element: str = "ancf24", material: Material | None = None,
                 model: str = "ecm", maps=None, rotation: str | None = None,
                 k2: float = 5 / 6, k3: float = 5 / 6, axial_points: int | None = None,
                 section_points=DEFAULT_SECTION_POINTS, centerline_points: int | None = None,
                 kernel: str = "gram", integration: str = "full", rotation_frame: str = "reference",
                 rotary_inertia=None, joints=(), free_bodies=()):
        if kernel not in ("gram", "points"):
            raise ValueError(f"unknown force kernel {kernel!r}; choose 'gram' or 'points'")
        self.spec = element_spec(element)
        if model not in MODELS:
            raise ValueError(f"unknown elastic model {model!r}; choose from {', '.join(MODELS)}")
        if not isinstance(material, Material):
            raise ValueError("material must be a skfem_crbf.Material")
        if integration not in INTEGRATIONS:
            raise ValueError(f"unknown integration {integration!r}; choose from {', '.join(INTEGRATIONS)}")
        k2, k3 = check_positive(k2, "k2"), check_positive(k3, "k3")
        axial_points, section_points, centerline_points = check_rule_points(axial_points, section_points,
                                                                            centerline_points)
        if not isinstance(beam, Beam):
            raise ValueError(f"beam must be a skfem_crbf Beam (straight_beam, arc_beam), got {type(beam).__name__}")
        self.beam, self.element, self.material, self.model = beam, element, material, model
        self.integration = integration
        self.rotary_inertia = check_rotary_inertia(rotary_inertia, material)
        self.k2, self.k3 = k2, k3
        self.display_name, self.parent = self.spec.display_name, self.spec.parent
        if maps is None:
            m = self.spec.nodal_map(rotation)
            maps = [m] * beam.nnodes
        if len(maps) != beam.nnodes:
            raise ValueError(f"need one nodal map per node ({beam.nnodes}), got {len(maps)}")
        self.joints = list(joints)
        fb = FreeBodyNodes(free_bodies, self.parent, beam.nnodes)
        maps = list(maps) + fb.maps
        self.layout = NodalLayout(maps, joint_ties(self.joints, maps[:fb.n_named]) + fb.ties)
        if self.layout.parent != self.parent:
            raise ValueError(f"nodal maps are on parent {self.layout.parent!r}, element "
                             f"{element!r} needs {self.parent!r}")

        axial_points = DEFAULT_AXIAL_POINTS[self.parent] if axial_points is None else axial_points
        centerline_points = axial_points if centerline_points is None else centerline_points
        self.quadrature = dict(axial=axial_points, section=tuple(section_points),
                               centerline=centerline_points)
        elem_cls = PARENTS[self.parent]
        # scikit-fem: the DOF numbering and boundary selection of the vector element (skfem's Dofs,
        # without evaluating a basis), scalar bases (fresh element instances) for the axial quadrature.
        self._vector_elem, self._dofs = vector_numbering(beam.mesh, elem_cls)  # shared per topology
        self._basis = None
        self.elem = self._vector_elem.elem
        self.element_dofs = self._dofs.element_dofs
        self.n_e = self.layout.n_e  # the beam's coordinates (scikit-fem's numbering), then the free bodies'
        if self._dofs.N + fb.e0.size != self.n_e:  # pragma: no cover - consistency of the two numberings
            raise RuntimeError("DOF numbering mismatch between scikit-fem and the nodal layout")
        self.e0 = np.concatenate([beam.nodal_reference(self.elem.dofnames).reshape(-1), fb.e0])
        if rotation_frame not in ("reference", "global"):
            raise ValueError(f"rotation_frame must be 'reference' or 'global', got {rotation_frame!r}")
        self.rotation_frame = rotation_frame
        if rotation_frame == "reference":
            self.layout.set_reference(self.e0)
        check_joints(self.layout, self.joints, self.e0)
        self.p0 = self.layout.from_ancf(self.e0)
        # e[_gather] is the (nel, 3, nsh) nodal-matrix array, contiguous, in one indexing step
        nd, nel = self.element_dofs.shape
        self._gather = np.ascontiguousarray(self.element_dofs.reshape(nd // 3, 3, nel).transpose(2, 1, 0))
        E0 = self.element_coordinates(self.e0)

        translation = translation_coefficients(self.elem)
        self.rules = self._build_rules(E0, translation, axial_points, self.quadrature["section"], centerline_points)
        self.volume_rule, self.kernel = self.rules[0], kernel
        self.form = gram.gram_form(self.rules, E0, translation, self.correction) if kernel == "gram" else None
        self._assembler = assembler(self.element_dofs.T, self.n_e)  # shared per topology
        # element nodes (2, nel') and ANCF DOFs (nel', 2 ne) of the elements, then the free bodies' pseudo-elements
        self.pairs, self.pair_dofs = fb.pairs(beam.mesh.t, self.layout.ne)
        self.free_bodies = fb.bodies(self.pair_dofs, self.nelements)
        self._mass = self._mass_el = self._mass_key = self._reduced = None

    def _build_rules(self, E0, translation, axial_points, section_points, centerline_points):
        """Integration rules of the elastic energy (:func:`~skfem_crbf.forces.integration.energy_rules`).

        GCM: the volume with D (Eq. 25); ECM: the volume with D0 and the
        centreline with Dv (Eq. 26); ``selective`` splits them by strain group
        and sets ``self.correction`` (:mod:`skfem_crbf.forces.chord`; None for ``full``).
        """
        beam, elem_cls = self.beam, PARENTS[self.parent]
        axial_intorder(axial_points), axial_intorder(centerline_points)  # checks the counts
        parts = [self.material.D()] if self.model == "gcm" else list(ecm_split(self.material, self.k2, self.k3))
        sections = {"volume": section_rule(beam.width, beam.height, *section_points),
                    "centerline": centerline_rule(beam.width, beam.height)}
        mesh = beam.mesh
        # one rule per class of equal elements (bit-identical geometry), shared across models
        lengths = mesh.p[0, mesh.t[1]] - mesh.p[0, mesh.t[0]]
        classes = element_classes(E0, translation, lengths)
        self.correction = selective_correction(self.parent, self.elem.dofnames, parts, self.integration,
                                               sections["volume"], lengths, E0)
        return [class_rule(axial, mesh, elem_cls, E0, classes, sections[section], D)
                for axial, section, D in energy_rules(self.parent, self.model, parts, self.integration,
                                                      axial_points, centerline_points)]

    def describe(self) -> dict:
        """Everything needed to build this model again (for summary.json and reports)."""
        rotations = sorted({m.rotation.name for m in self.layout.maps[:self.beam.nnodes] if m.rotation is not None})
        return {"element": self.element, "elements": int(self.nelements), "elastic_model": self.model,
                "integration": self.integration, "rotation": rotations[0] if len(rotations) == 1 else rotations,
                "rotation_frame": self.rotation_frame, "kernel": self.kernel,
                "material": {"E": self.material.E, "nu": self.material.nu, "rho": self.material.rho},
                "section": {"width": self.beam.width, "height": self.beam.height},
                "rotary_inertia": None if self.rotary_inertia is None else list(self.rotary_inertia),
                "length": float(np.ptp(self.beam.mesh.p[0])), "k2": self.k2, "k3": self.k3,
                "quadrature": {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.quadrature.items()}}

    @property
    def basis(self) -> CellBasis:
        """scikit-fem vector basis (3 components) of the parent element, built on first use.

        For user forms (``skfem.asm``) on the beam's centreline mesh; the
        package's own integration does not need it.
        """
        if self._basis is None:
            self._basis = CellBasis(self.beam.mesh, self._vector_elem,
                                    intorder=axial_intorder(self.quadrature["axial"]))
        return self._basis

    # ----------------------------------------------------------------- sizes
    @property
    def n_p(self) -> int:
        """Number of reduced (solver) coordinates."""
        return self.layout.n_p

    @property
    def nelements(self) -> int:
        return self.beam.mesh.nelements

    # ------------------------------------------------------------ assembly
    def _assemble_vector(self, fe: np.ndarray) -> np.ndarray:
        return self._assembler.vector(fe)

    def _assemble_matrix(self, Ke: np.ndarray) -> sp.csr_matrix:
        return self._assembler.csr(Ke)

    def element_coordinates(self, e: np.ndarray) -> np.ndarray:
        """Per-element nodal matrices (nel, 3, nsh) of an ANCF vector."""
        return e[self._gather]

    def element_forces(self, E: np.ndarray, tangent: bool = True):
        """Per-element internal forces (nel, 3 nsh) and tangents of nodal matrices ``E``."""
        if self.form is not None:
            return gram.internal_forces(E, self.form, tangent=tangent)
        return internal_forces(E, self.rules, tangent=tangent, correction=self.correction)

    def internal_force(self, e: np.ndarray, tangent: bool = True):
        """ANCF internal force f = dU/de (= -Q_e) and, optionally, K_e = df/de."""
        out = self.element_forces(self.element_coordinates(e), tangent=tangent)
        if tangent:
            return self._assemble_vector(out[0]), self._assemble_matrix(out[1])
        return self._assemble_vector(out)

    def strain_energy(self, e: np.ndarray) -> float:
        """Total elastic energy U (Eq. 25 / 26)."""
        E = self.element_coordinates(e)
        if self.form is not None:
            return float(gram.strain_energy(E, self.form).sum())
        return float(strain_energy(E, self.rules, correction=self.correction).sum())

    def strain_energies(self, e: np.ndarray) -> np.ndarray:
        """:meth:`strain_energy` of every row of ``e`` (k, n_e), a block of output samples, (k,)."""
        if self.form is None or not compiled_by(type(self), "strain_energies", ("strain_energy",)):
            # a subclass that changes strain_energy only is asked row by row
            return np.array([self.strain_energy(x) for x in e])
        U = gram.strain_energies(np.asarray(e, dtype=float)[:, self._gather], self.form)
        # numpy's pairwise sum of each contiguous row: strain_energy's sums, to the bit
        return np.ascontiguousarray(U).sum(axis=1)

    def element_mass(self) -> np.ndarray:
        """Element ANCF mass matrices (nel, 3 nsh, 3 nsh), with the ``rotary_inertia`` rule if set (cached)."""
        if self._mass_el is None:
            rho = self.material.rho
            scale = section_mass_scale(self.elem, self.beam.width, self.beam.height, rho, self.rotary_inertia)
            rule = self.volume_rule  # computed per class of equal elements
            # the masses follow from the class rule (its key), the element classes, rho and the scale
            key = None if rule.key is None else \
                (rule.key, rule.cls.tobytes(), np.float64(rho).tobytes(), None if scale is None else scale.tobytes())
            M = _MASS_CACHE.get(key)
            if M is None:
                M = rule.expand(consistent_mass(rule.classes(), rho, scale))
                M.flags.writeable = False  # shared by the models of one key
                _MASS_CACHE.put(key if M.nbytes <= MASS_CACHE_BYTES else None, M)
            self._mass_el, self._mass_key = M, key
        return self._mass_el

    def mass_matrix(self) -> sp.csr_matrix:
        """Constant ANCF mass matrix M = int rho S^T S dV (sparse, cached)."""
        if self._mass is None:
            self._mass = self._assemble_matrix(self.element_mass())
        return self._mass

    def gravity_force(self, g) -> np.ndarray:
        """Generalized ANCF force of gravity ``g`` (3,) in m/s^2."""
        rule, b = self.volume_rule, self.material.rho * np.asarray(g, float)
        # the force follows from the class rule, the classes, rho g and the scatter: a copy of a cached one
        key = None if rule.key is None or self._assembler.key is None or self.n_e * 8 > GRAVITY_CACHE_BYTES else \
            ("gravity", rule.key, rule.cls.tobytes(), b.shape, b.tobytes(), self._assembler.key)
        f = _GRAVITY_CACHE.get(key)
        if f is None:
            f = self._assemble_vector(rule.expand(body_force(rule.classes(), b)))
            f.flags.writeable = False
            _GRAVITY_CACHE.put(key, f)
        return f.copy()

    def to_ancf(self, p: np.ndarray) -> np.ndarray:
        """ANCF nodal coordinates e = f(p)."""
        return self.layout.to_ancf(p)

    def reduced_forces(self, p: np.ndarray, fext, Kext=None, tangent: bool = True, reduced=None):
        """``B^T (f_int(e) - F_ext)`` and the element arrays of its tangent, element by element.

        Parameters
        ----------
        p
            Reduced coordinates (all of them).
        fext
            ANCF external force at this state (array of n_e).
        Kext
            ``dF_ext/de`` (sparse, node-local: nodal moments) or None; loads
            that couple different nodes need :meth:`reduced_residual`.
        reduced
            :class:`~skfem_crbf.model.reduced.ReducedMap` of the coordinates to keep
            (default: all).

        Returns
        -------
        r : ndarray
            Residual on the kept coordinates.
        S : ndarray (nel, nd, nd), only if ``tangent``
            ``B^T K B + sum_i R_i d2e_i/dp2 - B^T K_ext B`` per element, for
            ``reduced.band`` / ``reduced.csr``.
        """
        red = self._reduced_all() if reduced is None else reduced
        e, Bn, Hn = red.kinematics(p, second=tangent)
        out = self.element_forces(self.element_coordinates(e), tangent=tangent)
        fel, Kel = out if tangent else (out, None)
        R = self._assemble_vector(fel) - fext
        r = red.reduce(Bn, R)
        if not tangent:
            return r
        nb = None if Kext is None else -node_blocks_of(Kext, self.layout.nnodes, self.layout.ne)  # bodies too
        return r, red.tangent(Bn, Hn, Kel, R, nb)

    def reduced_residual(self, p: np.ndarray, fext, Kext=None, tangent: bool = True):
        """Residual ``B^T (f_int(e) - F_ext(e))`` and its tangent (CSR) on all reduced coordinates.

        The tangent is ``K_p = B^T K_e B - sum_i Q_i d2e_i/dp2`` with Q the
        total generalized ANCF force (see :meth:`reduced_forces`).
        """
        rest = None
        if tangent and Kext is not None:
            Kext, rest = split_node_local(Kext, self.layout.ne)
        out = self.reduced_forces(p, fext, Kext, tangent)
        if not tangent:
            return out
        K = self._reduced_all().csr(out[1])
        if rest is not None:  # couplings between nodes: the global sparse B^T K_ext B
            _, B = self.layout.evaluate(p)
            K = (K - B.T @ rest @ B).tocsr()
        return out[0], K

    def _reduced_all(self):
        if self._reduced is None:
            self._reduced = ReducedMap(self)
        return self._reduced

    # ------------------------------------------------------------ selection
    def nodes(self, where) -> np.ndarray:
        """Node indices selected like scikit-fem's ``basis.get_dofs(where)`` (see :mod:`.selection`)."""
        return select_nodes(self, where)

    def dofs(self, where, names=None) -> np.ndarray:
        """Reduced DOF indices of the selected nodes, optionally only some names (see :mod:`.selection`)."""
        return select_dofs(self, where, names)

    def clamp(self, where) -> np.ndarray:
        """DOFs of a clamp: every reduced coordinate of the selected nodes."""
        return self.dofs(where)

    def spherical_joint(self, where) -> np.ndarray:
        """DOFs of a spherical joint: the position r of the selected nodes."""
        return self.dofs(where, ["r"])

    def node_position(self, e: np.ndarray, node: int) -> np.ndarray:
        """Position r of a node from an ANCF vector."""
        k = self.layout.ne
        return e[node * k:node * k + 3]

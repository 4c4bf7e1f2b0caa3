"""Quadrature: scikit-fem's axial Gauss rule times a cross-section rule.

The volume rule of a beam element is the tensor product of the axial
Gauss-Legendre rule that scikit-fem's ``CellBasis`` evaluates on
``MeshLine1`` and a Gauss rule over the rectangular W x H cross-section.
The ECM centreline rule (Eq. 26, second term) takes the same axial points
at y = z = 0 with weight W*H.

Defaults (the paper's tables are reproduced with them):

* ANCF24: 5 axial points, 3 x 3 over the section, 5 on the centreline.
* LINBEAM18: 3 axial points (the minimum that reproduces Tables 3/5),
  3 x 3 over the section, 3 on the centreline.

Reduced rules (e.g. 3 axial x 2 x 2) are cheaper; for the large-load
cantilever they change the tip value by up to about 7e-4 relative, see
``docs/validation.md``.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..kinematics.checks import check_count
from ..kinematics.lru import LRUCache  # noqa: F401 - the set-up caches' class, used here and by gram

DEFAULT_AXIAL_POINTS = {"ancf24": 5, "linbeam18": 3}
DEFAULT_SECTION_POINTS = (3, 3)


def axial_intorder(npoints: int) -> int:
    """scikit-fem integration order whose Gauss rule has ``npoints`` points."""
    if int(npoints) != npoints or npoints < 1:
        raise ValueError(f"number of axial quadrature points must be a positive integer, got {npoints}")
    return 2 * int(npoints) - 1


@lru_cache(maxsize=None)
def _leggauss(n: int):
    # numpy computes the rule from an eigenproblem each call; models are built often (sweeps, advisor)
    x, w = np.polynomial.legendre.leggauss(n)
    x.flags.writeable = w.flags.writeable = False
    return x, w


def section_rule(width: float, height: float, ny: int = 3, nz: int = 3):
    """Tensor Gauss-Legendre rule on [-W/2, W/2] x [-H/2, H/2].

    Returns
    -------
    y, z, w : ndarray
        Points and weights, ``w.sum() == width * height``.
    """
    for name, n in (("ny", ny), ("nz", nz)):
        if int(n) != n or n < 1:
            raise ValueError(f"section quadrature {name} must be a positive integer, got {n}")
    return tuple(a.copy() for a in _section_rule(float(width), float(height), int(ny), int(nz)))


@lru_cache(maxsize=64)
def _section_rule(width: float, height: float, ny: int, nz: int):
    gy, wy = _leggauss(ny)
    gz, wz = _leggauss(nz)
    Y, Z = np.meshgrid(gy * width / 2, gz * height / 2, indexing="ij")
    W = np.outer(wy * width / 2, wz * height / 2)
    return Y.ravel(), Z.ravel(), W.ravel()


def centerline_rule(width: float, height: float):
    """The ECM centreline 'rule': the point y = z = 0 with weight W*H."""
    return np.zeros(1), np.zeros(1), np.array([width * height])


class IntegrationRule:
    """Precomputed data of one integration rule over all elements.

    The data are held once per class of elements with bit-identical
    reference geometry (``cls``, see :func:`element_classes`; None: one
    row per element) and expanded to every element on first use, so a
    uniform mesh of any size stores one element's rule.

    Attributes
    ----------
    N : ndarray (nel, nq, nsh)
        Scalar shape functions S_a at the points.
    g : ndarray (nel, nq, nsh, 3)
        ``J0^-1 R0``-pushed gradients: ``F = sum_a e_a g_a^T`` is the
        deformation gradient in the local orthonormal reference frame R0.
    w : ndarray (nel, nq)
        Physical weights ``w_x l * w_yz * det J0``.
    D : ndarray (6, 6)
        Elasticity matrix used with this rule.
    cls : ndarray (nel,) of int or None
        Row of each element in the class arrays.
    key
        Hashable identity of the class data (None if not from :func:`class_rule`).
    """

    def __init__(self, N: np.ndarray, g: np.ndarray, w: np.ndarray, D: np.ndarray, cls=None, key=None):
        self._data = {"N": N, "g": g, "w": w}
        self.D = np.asarray(D, dtype=float)
        self.cls = cls
        self.key = key
        self._full: dict = {}

    def _element_array(self, name: str) -> np.ndarray:
        if self.cls is None:
            return self._data[name]
        if name not in self._full:  # a copy per model: the class data are shared between models
            x = self._data[name]
            # N in the layout build_rule gives it (shape functions outermost), so that sums over
            # it (mass, loads) add in the same order as on a rule built element by element
            self._full[name] = np.ascontiguousarray(x.transpose(2, 0, 1)[:, self.cls]).transpose(1, 2, 0) \
                if name == "N" else x[self.cls]
        return self._full[name]

    N = property(lambda self: self._element_array("N"), doc="Shape functions (nel, nq, nsh).")
    g = property(lambda self: self._element_array("g"), doc="Pushed gradients (nel, nq, nsh, 3).")
    w = property(lambda self: self._element_array("w"), doc="Physical weights (nel, nq).")

    def classes(self) -> "IntegrationRule":
        """The rule on one representative element per class (rows of :attr:`cls`)."""
        if self.cls is None:
            return self
        return IntegrationRule(self._data["N"], self._data["g"], self._data["w"], self.D)

    def expand(self, x: np.ndarray) -> np.ndarray:
        """Per-element array of per-class rows ``x`` (computed on :meth:`classes`)."""
        return x if self.cls is None else x[self.cls]


def section_factors(kinds, y, z):
    """Cross-section factors c_a(y, z) and their gradients for each kind."""
    c = np.empty((len(kinds), y.size))
    dc = np.zeros((len(kinds), y.size, 2))
    for a, k in enumerate(kinds):
        if k == "1":
            c[a] = 1.0
        elif k == "y":
            c[a] = y
            dc[a, :, 0] = 1.0
        elif k == "z":
            c[a] = z
            dc[a, :, 1] = 1.0
        else:
            raise ValueError(f"unknown section factor {k!r}")
    return c, dc


def translation_coefficients(elem) -> np.ndarray:
    """t with ``sum_a t_a S_a = 1``: the rigid translation of an element of a parent basis.

    The position functions (DOF name ``r``, section factor 1) of the two
    nodes sum to one for both parents (Hermite H1 + H3, linear N1 + N2), so
    t is 1 on them and 0 on the gradient functions, exactly; the first local
    function is node 0's position.
    """
    return np.array([1.0 if name == "r" else 0.0 for _node in (0, 1) for name in elem.dofnames])


def relative_to_first_node(E: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Nodal matrices (nel, 3, nsh) with each element's first nodal position subtracted.

    A rigid translation (``t`` from :func:`translation_coefficients`): strains
    are unchanged, and the entries stay of the element's size, not of its
    distance from the origin.
    """
    return E - E[:, :, :1] * t[None, None, :]


def build_rule(basis, E0: np.ndarray, y, z, wyz, D: np.ndarray, classes=None, axes=None) -> IntegrationRule:
    """Tensor the scikit-fem axial rule of ``basis`` with a section rule.

    Parameters
    ----------
    basis
        Scalar ``CellBasis`` of a parent element (``ElementLineBeam``).
    E0 : ndarray (nel, 3, nsh)
        Reference nodal coordinates per element (X = S e0, Eq. 25).
    y, z, wyz
        Section points and weights (``section_rule`` or ``centerline_rule``).
    D
        Elasticity matrix to store with the rule.
    classes : ndarray (nel,) of int, optional
        If the rows of ``E0`` (and the elements of ``basis``) are classes of
        elements: the class of each element, to name the elements in errors.
    """
    elem = basis.elem
    nsh = elem.nshape
    kinds = [s for _, s in elem.local_functions()]
    phi = np.array([np.asarray(basis.basis[a][0]) for a in range(nsh)])  # (nsh, nel, nqa)
    dphi = np.array([basis.basis[a][0].grad[0] for a in range(nsh)])
    c, dc = section_factors(kinds, np.asarray(y), np.asarray(z))  # (nsh, ns), (nsh, ns, 2)
    nel, nqa = phi.shape[1:]
    ns = c.shape[1]
    N = np.einsum("aeq,as->eqsa", phi, c)
    dN = np.empty((nel, nqa, ns, nsh, 3))
    dN[..., 0] = np.einsum("aeq,as->eqsa", dphi, c)
    dN[..., 1] = np.einsum("aeq,as->eqsa", phi, dc[..., 0])
    dN[..., 2] = np.einsum("aeq,as->eqsa", phi, dc[..., 1])
    N = N.reshape(nel, nqa * ns, nsh)
    dN = dN.reshape(nel, nqa * ns, nsh, 3)
    # J0 from positions relative to each element's first node: the gradient of a
    # constant vanishes, and far from the origin this keeps J0 (and g) exact to
    # the element's own size instead of to the distance from the origin
    t = translation_coefficients(elem)
    if not np.allclose(N @ t, 1.0, rtol=0, atol=1e-12):  # pragma: no cover - true for both parents
        raise RuntimeError("the position functions of the parent basis do not sum to one")
    J0 = np.einsum("eka,eqaj->eqkj", relative_to_first_node(E0, t), dN)
    detJ0 = np.linalg.det(J0)
    if np.any(~np.isfinite(detJ0)) or np.any(detJ0 <= 0):
        bad = np.unique(np.nonzero(~(detJ0 > 0))[0])
        if classes is not None:
            bad = np.flatnonzero(np.isin(classes, bad))
        raise ValueError(
            f"reference configuration is degenerate or inverted (det J0 <= 0) in elements {bad.tolist()[:10]}; "
            "check the cross-section axes and that the beam is not curved more tightly than its section")
    # Strain is measured in the local orthonormal frame R0 of the reference
    # (Gram-Schmidt of J0, tangent first), so that D0 of the ECM stays
    # aligned with the beam axis whatever the beam's direction; a rule may
    # name its own axes instead (the section axes of the selective nodal rule).
    if axes is None:
        Q, Rr = np.linalg.qr(J0)
        Q = Q * np.sign(np.diagonal(Rr, axis1=-2, axis2=-1))[..., None, :]
    else:
        Q = axes(J0)
    T = np.linalg.solve(J0, Q)  # J0^-1 R0 (or J0^-1 axes)
    g = np.einsum("eqak,eqkj->eqaj", dN, T)
    wq = (basis.dx[:, :, None] * np.asarray(wyz)[None, None, :]).reshape(nel, nqa * ns)
    return IntegrationRule(N=N, g=g, w=wq * detJ0, D=np.asarray(D, dtype=float))


def element_classes(E0: np.ndarray, t: np.ndarray, lengths: np.ndarray):
    """Classes of elements whose rules are bit for bit the same.

    A rule of an element depends on its reference nodal matrix shifted to
    its first node (:func:`relative_to_first_node`) and on its length in
    the arc-length mesh, nothing else: elements with the same bytes of both
    share their rule.  Returns ``(cls, reps, key)``: class per element
    (numbered in order of first appearance), the first element of each
    class and the key rows (ncls, 3 nsh + 1) of the classes.
    """
    E0, t = np.ascontiguousarray(E0, dtype=float), np.ascontiguousarray(t, dtype=float)
    lengths = np.ascontiguousarray(lengths, dtype=float)
    ck = None if E0.nbytes > CLASS_CACHE_BYTES else \
        (E0.shape, E0.tobytes(), t.tobytes(), lengths.shape, lengths.tobytes())  # the bytes of every input
    out = _CLASS_CACHE.get(ck)
    if out is None:
        out = _CLASS_CACHE.put(ck, _element_classes(E0, t, lengths))
    return out


def _element_classes(E0, t, lengths):
    nel = E0.shape[0]
    key = np.ascontiguousarray(np.concatenate([relative_to_first_node(E0, t).reshape(nel, -1),
                                               lengths.reshape(nel, 1)], axis=1))
    bits = key.view(np.int64)
    if nel and (bits == bits[0]).all():  # a uniform mesh: one class, what the sort below finds too
        out = np.zeros(nel, dtype=np.int64), np.zeros(1, dtype=np.int64), key[[0]]
    else:
        rows = key.view(np.dtype((np.void, key.shape[1] * key.itemsize))).ravel()  # compares bytes: -0.0 != 0.0
        _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
        order = np.argsort(first)
        rank = np.empty(order.size, dtype=np.int64)
        rank[order] = np.arange(order.size)
        out = rank[inverse.ravel()], first[order], key[first[order]]
    for a in out:
        a.flags.writeable = False  # shared by the models of one geometry
    return out


#: rules of recently built element classes, shared by models of equal geometry
_RULE_CACHE = LRUCache(64)
#: element classes (:func:`element_classes`) of recently seen reference geometries
_CLASS_CACHE = LRUCache(32)
#: larger meshes are classified afresh (their key would hold the reference coordinates)
CLASS_CACHE_BYTES = 2 ** 18
#: meshes with more classes than this are not cached (non-uniform meshes: little to share, much to keep)
CACHE_MAX_CLASSES = 64


def clear_caches() -> None:
    """Forget every cached rule and element classification (for tests and memory)."""
    _RULE_CACHE.clear()
    _CLASS_CACHE.clear()


def class_rule(axial, mesh, elem_cls, E0: np.ndarray, classes, section, D: np.ndarray) -> IntegrationRule:
    """The rule ``axial`` x ``section`` of a model, computed once per element class.

    Parameters
    ----------
    axial
        :class:`~skfem_crbf.forces.integration.AxialRule`.
    mesh, elem_cls
        The beam's ``MeshLine1`` and the parent element class.
    E0
        Reference nodal matrices (nel, 3, nsh).
    classes
        ``(cls, reps, key)`` of :func:`element_classes`.
    section
        ``(y, z, w)`` of :func:`section_rule` or :func:`centerline_rule`.
    D
        Elasticity matrix to store with the rule.

    The class rule is the rule of :func:`build_rule` on a mesh of the
    classes' first elements (the same arithmetic on the same numbers) and
    is shared with every later model of the same classes.
    """
    cls, reps, key = classes
    y, z, w = (np.ascontiguousarray(a, dtype=float) for a in section)
    ck = None
    if reps.size <= CACHE_MAX_CLASSES:
        ck = (elem_cls.__module__, elem_cls.__qualname__, axial, key.shape, key.tobytes(), y.tobytes(),
              z.tobytes(), w.tobytes())
    data = _RULE_CACHE.get(ck)
    if data is None:
        p, t = mesh.p, mesh.t
        nodes = t[:, reps].T.ravel()  # each class's first element, on its own two nodes
        sub = type(mesh)(p[:, nodes], np.arange(nodes.size).reshape(-1, 2).T)
        rule = build_rule(axial.basis(sub, elem_cls()), E0[reps], y, z, w, D, classes=cls, axes=axial.axes)
        data = tuple(rule._data[name] for name in ("N", "g", "w"))
        for a in data:
            a.flags.writeable = False  # shared between models
        _RULE_CACHE.put(ck, data)
    return IntegrationRule(*data, D, cls=cls, key=ck)


#: largest number of Gauss points per direction a rule may have (beyond it only memory grows)
MAX_RULE_POINTS = 50


def check_rule_points(axial_points, section_points, centerline_points):
    """The quadrature counts of a model checked (None keeps the element's default)."""
    if axial_points is not None:
        axial_points = check_count(axial_points, "the axial quadrature points (axial_points)",
                                   maximum=MAX_RULE_POINTS)
    if centerline_points is not None:
        centerline_points = check_count(centerline_points, "the centreline quadrature points (centerline_points)",
                                        maximum=MAX_RULE_POINTS)
    if not isinstance(section_points, (tuple, list, np.ndarray)) or len(section_points) != 2:
        raise ValueError(f"section_points must be two counts (ny, nz), got {section_points!r}")
    section_points = tuple(check_count(n, "the section quadrature points (section_points)",
                                       maximum=MAX_RULE_POINTS) for n in section_points)
    return axial_points, section_points, centerline_points

"""A :class:`~skfem_crbf.model.system.BeamSystem` as plain arrays, for the compiled time step.

:func:`step_data` flattens what the NumPy residual reads from the model,
its layout and the reduced map (element nodes and DOFs, the Gram form,
element masses with the bodies, every node's map codes and reference
frame, the free and driven coordinates, the band) into one
:class:`StepData` named tuple that numba functions take as one argument.
:func:`compiled_support` says whether a system can take the compiled
path, and why not.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..kinematics.rotations_numba import rotation_vector_constants


class StepData(NamedTuple):
    """Everything :func:`skfem_crbf.model.step_kernels.system_residual` needs (read only)."""

    identity: bool          # every node an ANCF node without ties: p is e
    symmetric: bool         # the iteration matrix is symmetric (identity, no node-local loads): Cholesky
    n: int                  # free coordinates
    kl: int                 # band of the iteration matrix
    ku: int
    t: np.ndarray           # (2, nel') element nodes, then the free bodies' pseudo-elements (mass only)
    edofs: np.ndarray       # (nel', 2 ne) ANCF index of each element coordinate
    eslots: np.ndarray      # (nel', 2 s) free index of each element's node coordinates, -1 if dropped
    gather: np.ndarray      # (nel, 3, nsh) ANCF index of each nodal-matrix entry (the elastic elements)
    slots: np.ndarray       # (nnodes, s) free index of each node coordinate, -1 if fixed or padding
    padded: np.ndarray      # (nnodes, s) reduced index of each node coordinate, -1 for padding
    M_el: np.ndarray        # (nel', 2 ne, 2 ne) element masses with the bodies
    E0: np.ndarray          # Gram form (skfem_crbf.forces.gram.GramForm)
    H: np.ndarray
    cls: np.ndarray
    pairs: np.ndarray
    index: np.ndarray
    translation: np.ndarray
    Hx: np.ndarray
    codes: np.ndarray       # (nnodes, nk) nodal-map source codes (skfem_crbf.kinematics.maps.fill_node)
    args: np.ndarray        # (nnodes, nk)
    th: np.ndarray          # (nnodes,) start of theta in the node's coordinates, -1 without rotation
    al: np.ndarray          # (nnodes,) position of alpha, -1 without
    kind: np.ndarray        # (nnodes,) compiled_kind of the rotation, -1 without
    threshold: np.ndarray   # (nnodes,) singularity threshold of moving rotation parameters, -inf if none
    A0: np.ndarray          # (nnodes, 3, 3) reference section frames
    has_A0: np.ndarray      # (nnodes,) bool: A = A0 R(theta) (else A = R(theta))
    owner_element: np.ndarray  # (nnodes,) element that takes the node's geometric block
    owner_slot: np.ndarray     # (nnodes,) 0 or 1: which of its nodes
    nl_kind: np.ndarray     # (L,) node-local loads (skfem_crbf.forces.node_loads_numba): kind
    nl_node: np.ndarray     # (L,) node
    nl_off: np.ndarray      # (L, 3) offsets of r, r_y, r_z in the node's ANCF coordinates
    nl_vec: np.ndarray      # (L, 3) moment or force (components)
    nl_follow: np.ndarray   # (L,) bool: a follower moment
    C: np.ndarray           # rotation vector constants (skfem_crbf.kinematics.rotations_numba)
    s_ser: np.ndarray
    u_ser: np.ndarray
    w_ser: np.ndarray


def compiled_support(system) -> str | None:
    """None if ``system`` can run the compiled step, else the reason it cannot (a sentence).

    The compiled step takes the loads' data (``compiled_record``) when the
    integrator is built: a load changed afterwards acts on the NumPy path only.
    """
    from .system import BeamSystem
    if type(system) is not BeamSystem:  # a subclass may change the equations
        return f"the system is a {type(system).__name__}, not a BeamSystem"
    return model_support(system.model, system.loads)


def model_support(model, loads) -> str | None:
    """None if the compiled residual covers ``model`` under ``loads`` (dynamics and statics), else why not."""
    if model.form is None:
        return "the model uses the point-by-point kernel (kernel='points'); the compiled step needs the Gram form"
    odd = split_loads(loads)[2]
    if odd:
        return (f"the load {odd[0]!r} depends on the configuration and has no compiled form (compiled_record); "
                "the compiled step takes dead loads, nodal moments and follower forces")
    for m in model.layout.maps:
        if m.rotation is not None and (getattr(m.rotation, "compiled_kind", None) not in (0, 1)
                                       or not compiled_by(type(m.rotation), "compiled_kind",
                                                          ("derivatives", "singularity_measure"))):
            return f"the rotation parametrisation {m.rotation.name!r} has no compiled kernel (compiled_kind)"
    return None


def split_loads(load, factors=()):
    """``(dead, node, other)``: the dead loads and the node-local loads with compiled forms, each with the
    time functions that scale it (``(load, factors)``), and the rest.

    The compiled step evaluates the dead loads' force once per step (it
    does not change during the iterations) and the node-local ones in each
    iteration, scaled by the product of their factors at the step's time.
    """
    from ..forces.loads import LoadSum, TimeScaled
    if getattr(load, "dead", False):
        return [(load, factors)], [], []
    if isinstance(load, LoadSum):
        parts = [split_loads(x, factors) for x in load.loads]
        return tuple(sum((p[i] for p in parts), []) for i in range(3))
    if isinstance(load, TimeScaled):
        return split_loads(load.load, factors + (load._factor,))
    if hasattr(load, "compiled_record") and compiled_by(type(load), "compiled_record", ("force", "stiffness")):
        return [], [(load, factors)], []
    return [], [], [load]


def compiled_by(cls, attribute: str, methods) -> bool:
    """True if the class that gives ``cls`` its ``attribute`` also gives it ``methods``.

    A subclass that changes a load's ``force`` (or a parametrisation's
    ``derivatives``) but inherits the compiled form would otherwise be
    integrated with its parent's formula.
    """
    owner = next(c for c in cls.__mro__ if attribute in c.__dict__)
    return all(next(c for c in cls.__mro__ if name in c.__dict__) is owner for name in methods)


def step_data(system) -> StepData:
    """The arrays of ``system`` (raises ``ValueError`` with the reason if :func:`compiled_support` objects)."""
    reason = compiled_support(system)
    if reason is not None:
        raise ValueError(reason)
    return model_data(system.model, system.reduced, system.loads, system.M_el)


def model_data(model, red, loads, M_el: np.ndarray) -> StepData:
    """The arrays of ``model`` on the free coordinates of the reduced map ``red`` under ``loads``.

    ``M_el`` are the element masses (zeros for statics).  The caller has
    checked :func:`model_support`.
    """
    layout = model.layout
    form = model.form
    nn, s = layout.nnodes, layout.s_max
    nk = len(layout.maps[0].kinds)
    codes = np.zeros((nn, nk), dtype=np.int64)
    args = np.zeros((nn, nk), dtype=np.int64)
    th = np.full(nn, -1, dtype=np.int64)
    al = np.full(nn, -1, dtype=np.int64)
    kind = np.full(nn, -1, dtype=np.int64)
    threshold = np.full(nn, -np.inf)
    A0 = np.broadcast_to(np.eye(3), (nn, 3, 3)).copy()
    has_A0 = np.zeros(nn, dtype=bool)
    for (m, nodes, pidx, eidx), frames in zip(layout.groups, layout.frames):
        codes[nodes], args[nodes], th[nodes], al[nodes] = m._codes, m._args, m._th, m._al
        if m.rotation is not None:
            kind[nodes] = m.rotation.compiled_kind
            # nodes whose rotation parameters are all fixed (a clamp) are not watched (as rotation_singularity)
            moving = (red._free_nodes[nodes][:, m.slices["theta"]] >= 0).any(axis=1)
            threshold[nodes] = np.where(moving, m.rotation.singularity_threshold, -np.inf)
        if frames is not None:
            A0[nodes], has_A0[nodes] = frames, True
    C, s_ser, u_ser, w_ser = rotation_vector_constants()
    records = [x.compiled_record() for x, _ in split_loads(loads)[1]]
    nl = len(records)
    i64 = lambda a: np.ascontiguousarray(a, dtype=np.int64)  # noqa: E731
    return StepData(
        identity=bool(layout.is_identity), symmetric=bool(layout.is_identity) and nl == 0, n=int(red.free.size),
        kl=int(red.assembler.kl), ku=int(red.assembler.ku),
        t=i64(model.pairs), edofs=i64(model.pair_dofs),  # elements, then the free bodies' pseudo-elements
        eslots=i64(np.concatenate([red._free_nodes[model.pairs[0]], red._free_nodes[model.pairs[1]]], 1)),
        gather=i64(model._gather), slots=i64(red._free_nodes),
        padded=i64(layout.padded_dofs), M_el=np.ascontiguousarray(M_el, dtype=float),
        E0=form.E0, H=form.H, cls=i64(form.cls), pairs=i64(form.pairs), index=i64(form.index),
        translation=np.ascontiguousarray(form.translation, dtype=float), Hx=form.Hx,
        codes=codes, args=args, th=th, al=al, kind=kind, threshold=threshold, A0=A0, has_A0=has_A0,
        owner_element=i64(red.owner_element), owner_slot=i64(red.owner_slot),
        nl_kind=np.array([r[0] for r in records], dtype=np.int64), nl_node=np.array([r[1] for r in records], dtype=np.int64),
        nl_off=np.array([r[2] for r in records], dtype=np.int64).reshape(nl, 3),
        nl_vec=np.array([r[3] for r in records], dtype=float).reshape(nl, 3),
        nl_follow=np.array([r[4] for r in records], dtype=np.bool_),
        C=np.ascontiguousarray(C), s_ser=np.ascontiguousarray(s_ser), u_ser=np.ascontiguousarray(u_ser),
        w_ser=np.ascontiguousarray(w_ser))


def time_record(fn) -> tuple | None:
    """``fn.compiled_record()`` (a time function's, :func:`skfem_crbf.forces.time_functions.evaluate`) if its
    class gives it with its formulas, else None: ``fn`` is then evaluated in Python."""
    if getattr(type(fn), "compiled_record", None) is None or \
            not compiled_by(type(fn), "compiled_record", ("__call__", "d1", "d2")):
        return None
    return tuple(float(x) for x in fn.compiled_record())

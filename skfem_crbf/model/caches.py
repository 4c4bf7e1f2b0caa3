"""The set-up caches of models and systems in one place, and one call that empties them all.

Models and systems built again and again (sweeps, studies, the advisor)
share what their inputs determine; every cache is keyed by those inputs
(arrays by their bytes) and holds read-only arrays or hands out copies:

=============================  ====================================  ==========================================
cache                          key                                   value
=============================  ====================================  ==========================================
``geometry._frame_of``         beam direction and normal (bytes)     section frame of a straight beam
``maps._REFERENCES``           nodal map, reference e0 and A0        reduced reference p0 (copied out)
``quadrature._CLASS_CACHE``    E0, translation, element lengths      element classes
``quadrature._RULE_CACHE``     element, axial rule, class geometry,  rule data N, g, w of the classes
                               section rule
``gram._FORM_CACHE``           rule keys, D, translation, chord      Gram form H of the classes
``assembly._NUMBERING``        parent, mesh topology                 scikit-fem DOF numbering
``assembly._CACHE``            DOF table, size                       scatter (CSR, band indices)
``reduced._INDEX_CACHE``       numbering, kept coordinates, pairs    index arrays of a ReducedMap
``beam._MASS_CACHE``           volume rule key, classes, rho, scale  element masses
``beam._GRAVITY_CACHE``        volume rule key, classes, rho g,      gravity force (copied out)
                               scatter
``linalg._FACTORS``            band bytes, or mass and scatter keys  banded LU of the mass
``selection._slots``           a node's DOF names, the names asked   their slots (no numbers)
``sensors._PROBE_CACHE``       element, mesh, e0, DOF table,         strain probes (read-only arrays)
                               section size, probe point
=============================  ====================================  ==========================================
"""
from __future__ import annotations

from ..forces import gram, quadrature
from ..kinematics import geometry, maps
from . import assembly, beam, linalg, reduced, selection


#: the emptying functions of caches in the layers above (output's strain probes): they register here, since
#: the model may not import them
_REGISTERED: list = []


def register_cache(clear) -> None:
    """Have :func:`clear_setup_caches` call ``clear()`` too (a cache of a layer above the model)."""
    if clear not in _REGISTERED:
        _REGISTERED.append(clear)


def clear_setup_caches() -> None:
    """Empty every set-up cache (for tests, and to measure a model's own memory)."""
    geometry._frame_of.cache_clear()
    maps.clear_cache()
    quadrature.clear_caches()
    gram.clear_cache()
    assembly.clear_cache()
    reduced.clear_cache()
    beam.clear_cache()
    linalg.clear_cache()
    selection._slots.cache_clear()
    for clear in _REGISTERED:
        clear()

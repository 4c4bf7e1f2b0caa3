"""Tables 2-5 of the paper (section 7.1), a few cells per column.

Independent values: the paper's printed tables (``paper_tables.json``),
and for the large-load CRBF cells, which the paper's own columns do not
match (see docs/validation.md), the values of the formulation as specified
quoted in the CRBF issue from an independent implementation.
"""
import numpy as np
import pytest

from skfem_crbf.scenes.paper import solve_cantilever
from skfem_crbf.studies.paper_data import static_cells
from skfem_crbf.studies.static_tables import richardson_limit

SMALL_TOL = 2e-5   # the paper prints five digits
LARGE_TOL = 1e-6


def _pick(table, element, model, ns):
    return [c for c in static_cells(table) if c[1] == element and c[2] == model and c[3] in ns]


PARENT_CELLS = (
    [c for el in ("ancf24", "crbf18", "crbf14") for mod in ("gcm", "ecm")
     for c in _pick("table2", el, mod, (5, 15))]
    + [c for el in ("linbeam18", "crbf12") for mod in ("gcm", "ecm")
       for c in _pick("table3", el, mod, (10, 40))]
    + [c for mod in ("gcm", "ecm") for c in _pick("table4", "ancf24", mod, (10, 40))]
    + [c for mod in ("gcm", "ecm") for c in _pick("table5", "linbeam18", mod, (20, 60))]
)


@pytest.mark.parametrize("cell", PARENT_CELLS, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}-{c[3]}")
def test_paper_cell(cell):
    table, element, model, n, load, paper = cell
    uy = solve_cantilever(element, n, load, model)["tip_displacement"][1]
    tol = SMALL_TOL if table in ("table2", "table3") else LARGE_TOL
    assert abs(uy / paper - 1) < tol


# (element, model, n): tip u_y of the formulation as specified (CRBF issue)
FORMULATION_VALUES = [
    ("crbf18", "gcm", 10, -0.559975), ("crbf18", "gcm", 40, -0.561208),
    ("crbf14", "ecm", 10, -0.705846), ("crbf14", "ecm", 40, -0.707179),
    ("crbf12", "gcm", 20, -0.555996), ("crbf12", "gcm", 40, -0.560053),
]


@pytest.mark.parametrize("element,model,n,value", FORMULATION_VALUES)
def test_large_load_crbf_formulation_values(element, model, n, value):
    uy = solve_cantilever(element, n, 6.25e7, model)["tip_displacement"][1]
    # the quoted values have six digits: 1e-5 relative is their resolution
    assert abs(uy / value - 1) < 1e-5


@pytest.mark.parametrize("table,element,model", [("table4", "crbf18", "ecm"),
                                                 ("table5", "crbf12", "gcm")])
def test_large_load_crbf_limit_matches_paper_limit(table, element, model):
    cells = sorted(_pick(table, element, model, range(1000)), key=lambda c: c[3])[-3:]
    ns = [c[3] for c in cells]
    ours = [solve_cantilever(element, n, 6.25e7, model)["tip_displacement"][1] for n in ns]
    lim_ours, _ = richardson_limit(ns, ours)
    lim_paper, _ = richardson_limit(ns, [c[5] for c in cells])
    assert abs(lim_ours / lim_paper - 1) < 3e-4
    # and the paper's column is stiffer than ours by about c / n (docs/validation.md)
    diff_n = [(c[5] - u) * n for c, u, n in zip(cells, ours, ns)]
    assert np.ptp(diff_n) < 0.05 * abs(np.mean(diff_n))


def test_small_load_ecm_near_analytic():
    # Eq. 27: -8.06159e-4 m; the converged ECM beam lies within 0.6 % of it
    uy = solve_cantilever("ancf24", 40, 6.25e4, "ecm")["tip_displacement"][1]
    assert abs(uy / -8.06159e-4 - 1) < 6e-3

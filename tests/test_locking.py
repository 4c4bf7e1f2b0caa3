"""integration='selective': no spurious modes, no locking on the roll-up and the 45-degree bend."""
import numpy as np
import pytest

from skfem_crbf import BeamModel, Material, straight_beam
from skfem_crbf.elements.registry import ELEMENTS
from skfem_crbf.scenes.locking import bend_45, rollup

from conftest import rollup_lowest_eigenvalue


def _eigenvalues(m, fixed=()):
    free = np.setdiff1d(np.arange(m.n_p), fixed)
    _, K = m.reduced_residual(m.p0, np.zeros(m.n_e))
    K = K.toarray()[np.ix_(free, free)]
    return np.linalg.eigvalsh(0.5 * (K + K.T))


@pytest.mark.parametrize("element", list(ELEMENTS))
@pytest.mark.parametrize("integration", ["full", "selective"])
@pytest.mark.parametrize("model,nu", [("gcm", 0.3), ("ecm", 0.0), ("ecm", 0.3)])
def test_free_beam_has_exactly_the_six_rigid_modes(element, integration, model, nu):
    m = BeamModel(straight_beam(1.0, 3, 0.1, 0.08), element, Material(1e6, nu), model, integration=integration)
    w = _eigenvalues(m)
    tiny = np.abs(w) < 1e-9 * np.abs(w).max()
    assert tiny.sum() == 6
    assert w[~tiny].min() > 0  # and nothing negative: the split keeps the energy positive


def test_selective_costs_nothing_per_evaluation():
    # the Gram form has one coefficient matrix per element whatever the rules: same size, same kernel
    full, sel = (BeamModel(straight_beam(1.0, 4, 0.1, 0.1), "ancf24", Material(1e6, 0.3), "ecm",
                           integration=i) for i in ("full", "selective"))
    assert sel.form.H.shape == full.form.H.shape and len(sel.rules) > len(full.rules)


@pytest.mark.parametrize("element,n", [("ancf24", 32), ("crbf18", 32), ("linbeam18", 32), ("crbf12", 32)])
def test_rollup_is_locking_free(element, n):
    # slender (L/h = 1000) and moderate (L/h = 100) beams differ by no more than the moderate beam's
    # thickness effect, of order (kappa h)^2 = 2.5e-4 (no locking left, which would grow with L/h)
    thin = rollup(element, n, 0.01, 0.25, integration="selective")
    thick = rollup(element, n, 0.1, 0.25, integration="selective")
    assert thin["error"] <= 1e-4 and thick["error"] <= 2.5e-4
    assert abs(thin["error"] - thick["error"]) <= 2.5e-4
    locked = rollup(element, n, 0.01, 0.25)
    assert locked["error"] > 10 * thin["error"]


def test_rollup_deformed_state_has_no_soft_spurious_mode():
    # the tangent of the equilibrium (elastic + the moment's stiffness) at the rolled-up state is as
    # stiff as at the start: its lowest eigenvalues stay those of bending (no near-zero mode)
    r = rollup("ancf24", 16, 0.01, 0.25, integration="selective")
    m = r["_model"]
    free = np.setdiff1d(np.arange(m.n_p), m.clamp(0))
    start = rollup_lowest_eigenvalue(r, 0.25, m.p0)
    assert rollup_lowest_eigenvalue(r, 0.25) > 0.5 * start
    # and at the straight reference (no locking there) the softest mode is the full integration's
    full = rollup("ancf24", 16, 0.01, 0.25)["_model"]
    _, K = full.reduced_residual(full.p0, np.zeros(full.n_e))
    assert start == pytest.approx(np.linalg.eigvalsh(K.toarray()[np.ix_(free, free)]).min(), rel=1e-3)


def test_bend_all_elements_agree_and_converge():
    tips = {el: bend_45(el, 32, integration="selective")["tip"] for el in ELEMENTS}
    ref = tips["ancf24"]
    for el, tip in tips.items():
        assert np.linalg.norm(tip - ref) < 0.06, el
    coarse = bend_45("ancf24", 16, integration="selective")["tip"]
    assert np.linalg.norm(coarse - ref) < 0.1
    # full integration: the linear elements lock (tens of units off at 16 elements)
    assert np.linalg.norm(bend_45("linbeam18", 16)["tip"] - ref) > 10


def test_cli_integration_option(capsys):
    import json
    from skfem_crbf.cli import main
    from skfem_crbf.scenes.paper import ANALYTIC_SMALL_TIP, solve_cantilever
    assert main(["cantilever", "--element", "linbeam18", "--elements", "16", "--model", "ecm",
                 "--integration", "selective", "--json"]) == 0
    tip = json.loads(capsys.readouterr().out)["tip_displacement"][1]
    assert tip == solve_cantilever("linbeam18", 16, model="ecm", integration="selective")["tip_displacement"][1]
    # the small-load cantilever is not locked either way; selective is as close to Eq. 27 as full
    full = solve_cantilever("linbeam18", 16, model="ecm")["tip_displacement"][1]
    assert abs(tip / ANALYTIC_SMALL_TIP - 1) < 0.01 and abs(full / ANALYTIC_SMALL_TIP - 1) < 0.02

"""The locking study and its page on a tiny subset: it runs, its JSON renders, its numbers check out."""
import numpy as np
import pytest

from skfem_crbf.scenes.locking import BEND_PUBLISHED, ROLLUP, rollup_exact
from skfem_crbf.studies import locking as study
from skfem_crbf.studies.pages import locking as page
from skfem_crbf.studies.pages.common import read_results, write_results

SUBSET = dict(elements=["ancf24", "crbf12"], rollup_h=(0.1,), rollup_f=(0.25,), static_meshes=(4, 8),
              bend_sides=(1.0,), cantilever_meshes=(4,), pendulum_elements=("crbf12",), pendulum_meshes=(5,),
              pendulum_t_end=0.1, pendulum_reference={**study.PENDULUM_REFERENCE, "elements": 5}, cost_repeats=2)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    work = tmp_path_factory.mktemp("locking")
    res = page.collect(work, **SUBSET)
    write_results(work / "locking.json", res)  # what the page is rendered from: JSON, not Python objects
    return work, read_results(work / "locking.json")


def _row(rows, **keys):
    (r,) = [r for r in rows if all(r[k] == v for k, v in keys.items())]
    return r


def test_rollup_against_euler_bernoulli(results):
    _, res = results
    L = ROLLUP["length"]
    r = _row(res["rollup"], element="ancf24", integration="selective", elements=8)
    # f = 1/4 bends the beam into a quarter circle of radius 2L/pi: tip (2L/pi, 2L/pi, 0)
    quarter = np.array([2 * L / np.pi, 2 * L / np.pi, 0.0])
    assert np.allclose(r["exact"], quarter, rtol=1e-12) and np.allclose(rollup_exact(0.25), quarter, rtol=1e-12)
    assert r["error"] == pytest.approx(np.linalg.norm(np.subtract(r["tip"], quarter)) / L, rel=1e-12)
    assert r["error"] < 1e-2
    # the linear element locks in shear with the paper's rules: ten times farther at the same mesh
    locked = _row(res["rollup"], element="crbf12", integration="full", elements=8)
    assert locked["error"] > 10 * _row(res["rollup"], element="crbf12", integration="selective", elements=8)["error"]


def test_bend_near_the_published_tip(results):
    _, res = results
    r = _row(res["bend"], element="ancf24", integration="selective", elements=8)
    for tip in BEND_PUBLISHED.values():  # within 2 % of the tip's distance from the origin
        assert np.linalg.norm(np.subtract(r["tip"], tip)) < 0.02 * np.linalg.norm(tip)
    assert r["error"] == 0.0 and r["dist_own_finest"] == 0.0  # the reference configuration itself
    coarse = _row(res["bend"], element="ancf24", integration="selective", elements=4)
    assert coarse["dist_reference"] == pytest.approx(np.linalg.norm(np.subtract(coarse["tip"], r["tip"])))


def test_cantilever_and_pendulum_rows(results):
    _, res = results
    from skfem_crbf.scenes.paper import ANALYTIC_SMALL_TIP, SMALL_LOAD
    r = _row(res["cantilever"], load=SMALL_LOAD, element="ancf24", integration="selective", elements=4)
    assert r["error"] == pytest.approx(abs(r["tip"] / ANALYTIC_SMALL_TIP - 1)) and r["error"] < 0.02
    rows = res["pendulum"]["rows"]
    assert {(r["integration"], r["elements"]) for r in rows} == {("full", 5), ("selective", 5)}
    assert all(r["completed"] and 0 < r["error"] < 1 for r in rows)
    # the same element and mesh do the same work per step with either option
    full, sel = (_row(rows, integration=i) for i in ("full", "selective"))
    assert full["steps"] == sel["steps"]


def test_page_renders_from_the_json(results, tmp_path):
    work, res = results
    assert all((work / name).stat().st_size > 0 for name in page.CHARTS)
    docs = tmp_path / "docs"
    assert page.main(["--docs", str(docs), "--work", str(work), "--render-only"]) == 0
    text = (docs / "locking.md").read_text()
    r = _row(res["rollup"], element="crbf12", integration="full", elements=8)
    assert f"{r['error']:.1e}" in text and "{{" not in text
    for row in res["cost"]:
        assert row["full_form"] == row["selective_form"]


def test_cheapest_and_first_within():
    rows = [{"element": "a", "integration": "full", "elements": n, "completed": True, "error": e, "wall_time_s": t}
            for n, e, t in ((4, 1e-2, 0.1), (8, 5e-4, 0.3), (16, 1e-4, 0.2), (32, np.nan, 0.01))]
    assert study.cheapest(rows, 1e-3)["elements"] == 16  # 8 and 16 reach it, 16 is faster
    assert study.cheapest(rows, 1e-3, exclude={("a", "full", 16)})["elements"] == 8
    assert study.cheapest(rows, 1e-6) is None
    assert study.first_within(rows, 1e-3) == {"a/full": 8}


def test_an_older_results_file_names_the_remedy(tmp_path):
    # --render-only on a results file written before the template gained a field: one clear error, no page
    from types import SimpleNamespace

    from skfem_crbf.studies.pages.common import TemplateError, make_page, write_results
    work, docs = tmp_path / "work", tmp_path / "docs"
    work.mkdir()
    docs.mkdir()
    write_results(work / "old.json", {"info": {}})
    old = SimpleNamespace(CHARTS=(), collect=None, render=lambda results: f"{results['new_field']}")
    with pytest.raises(TemplateError, match="without --render-only"):
        make_page(old, "old", docs, work, render_only=True)
    assert not (docs / "old.md").exists()

import warnings

import numpy as np
import pytest

# scikit-fem warns that our line elements have no global DOF locations
# for the vector basis; harmless (we never use basis.doflocs).
warnings.filterwarnings("ignore", message="Unable to calculate global DOF locations")


def _kernel_sources(pkg) -> str:
    """A digest of the package's compiled kernels: the files with ``@njit`` and the package modules they
    import from (constants such as ``VOIGT_PAIRS`` are frozen into the compiled code)."""
    import hashlib
    import re
    files = {f for f in pkg.rglob("*.py") if b"@njit" in f.read_bytes()}
    for f in list(files):
        for dots, name in re.findall(r"^from (\.+)([\w.]*) import", f.read_text(), re.M):
            base = f.parent
            for _ in range(len(dots) - 1):
                base = base.parent
            target = base.joinpath(*name.split(".")) if name else base
            for cand in (target.with_suffix(".py"), target / "__init__.py"):
                if cand.is_file():
                    files.add(cand)
    digest = hashlib.sha256()
    for f in sorted(files):
        digest.update(f.relative_to(pkg).as_posix().encode() + f.read_bytes())
    return digest.hexdigest()


def pytest_sessionstart(session):
    """Drop numba's on-disk caches of the package when a compiled kernel's source changed.

    numba checks only a cached function's own file: the compiled step, which
    inlines the residual kernels of other modules, would otherwise run the
    kernels as they were when it was cached (a silent wrong number after an
    edit).  A clean checkout or a fresh install has no cache and is unaffected.
    """
    from pathlib import Path
    import numba
    import skfem_crbf
    pkg = Path(skfem_crbf.__file__).resolve().parent
    digest = _kernel_sources(pkg)
    stamp = pkg / "__pycache__" / "kernel-sources.sha256"
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            return
        roots = [pkg] + ([Path(numba.config.CACHE_DIR)] if numba.config.CACHE_DIR else [])
        for root in roots:  # NUMBA_CACHE_DIR: numba keeps the caches there instead
            for f in [*root.rglob("*.nbi"), *root.rglob("*.nbc")]:
                if root == pkg or "skfem_crbf" in str(f):
                    f.unlink()
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only install: its caches were built from its own sources
        pass


def pytest_addoption(parser):
    parser.addoption("--fuzz-cases", type=int, default=None, metavar="N",
                     help="cases of the seeded fuzz test of bad input (tests/test_fuzz.py); default 600")


@pytest.fixture
def fuzz_cases(request):
    """Total number of fuzz cases (``--fuzz-cases N``; the default run takes 600)."""
    n = request.config.getoption("--fuzz-cases")
    return 600 if n is None else n


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def rigid_motion(model, R, c):
    """ANCF vector of the reference moved rigidly: r -> R r + c, gradients -> R grad."""
    nk = len(model.elem.dofnames)
    E = model.e0.reshape(-1, nk, 3) @ R.T
    E[:, model.elem.dofnames.index("r")] += c
    return E.ravel()


def random_rotation(rng):
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


@pytest.fixture
def cli_error(capsys):
    """``cli_error(argv, code=2) -> message``: run the command line in-process on bad input.

    Asserts that ``skfem_crbf.cli.main(argv)`` returns ``code`` (2 for bad
    arguments, 1 for input the library rejects) and writes exactly one line,
    ``skfem-crbf: error: <message>``, to stderr and nothing to stdout; an
    uncaught exception (a traceback for the user) fails the test.  Returns
    the message.
    """
    from skfem_crbf.cli import main

    def run(argv, code=2):
        capsys.readouterr()  # drop what earlier calls printed
        rc = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        assert rc == code, f"exit code {rc}, expected {code}; stderr: {err!r}"
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("skfem-crbf: error: "), err
        assert out == "", out
        return lines[0][len("skfem-crbf: error: "):]
    return run


def load_tangent_check(model, load, p, h=1e-6, rtol=1e-6):
    """Assert that the reduced tangent of ``load`` at ``p`` matches central differences of the residual."""
    def r(q):
        return model.reduced_residual(q, load.force(model.to_ancf(q)), tangent=False)
    e = model.to_ancf(p)
    _, K = model.reduced_residual(p, load.force(e), load.stiffness(e))
    fd = np.column_stack([(r(p + h * d) - r(p - h * d)) / (2 * h) for d in np.eye(model.n_p)])
    np.testing.assert_allclose(K.toarray(), fd, rtol=0, atol=rtol * np.abs(fd).max())


def iteration_matrix_check(system, q, v, qdd, d, beta_p=0.3, x=1e-6, rtol=1e-5, t=0.0):
    """Assert ``S d = d/dx r(q + beta_p x d, v, qdd + x d, t)`` for the iteration matrix S (gamma_p = 0)."""
    from skfem_crbf.model.linalg import band_to_dense
    _, ab = system.residual(q, v, qdd, t, tangent=True, beta_p=beta_p, gamma_p=0.0)
    S = band_to_dense(ab, system.assembler.kl, system.assembler.ku)
    fd = (system.residual(q + beta_p * x * d, v, qdd + x * d, t)
          - system.residual(q - beta_p * x * d, v, qdd - x * d, t)) / (2 * x)
    np.testing.assert_allclose(S @ d, fd, rtol=0, atol=rtol * np.abs(fd).max())


def rollup_lowest_eigenvalue(r, f, p=None):
    """Lowest eigenvalue of the free tangent (elastic + the end moment's stiffness) of a roll-up result ``r``.

    At its equilibrium, or at the reduced coordinates ``p``; ``f`` is the roll-up's moment fraction.
    """
    from skfem_crbf import nodal_moment
    from skfem_crbf.scenes.locking import ROLLUP
    m = r["_model"]
    n = m.nelements
    free = np.setdiff1d(np.arange(m.n_p), m.clamp(0))
    load = nodal_moment(m, n, (0.0, 0.0, f * 2 * np.pi * ROLLUP["EI"] / ROLLUP["length"]))
    p = r["_result"].p if p is None else p
    e = m.to_ancf(p)
    _, K = m.reduced_residual(p, load.force(e), load.stiffness(e))
    return np.sort(np.linalg.eigvals(K.toarray()[np.ix_(free, free)]).real)[0]

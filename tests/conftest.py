import warnings

import numpy as np
import pytest

# scikit-fem warns that our line elements have no global DOF locations
# for the vector basis; harmless (we never use basis.doflocs).
warnings.filterwarnings("ignore", message="Unable to calculate global DOF locations")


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

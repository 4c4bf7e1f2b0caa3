"""A block of output samples, for sensors that measure many samples in one call.

Where the integrator runs many output intervals in one compiled call
(:attr:`~skfem_crbf.solvers.genalpha.GeneralizedAlpha.blockable`),
:func:`~skfem_crbf.solvers.dynamic.simulate` hands the states of a block
to the sensors at once: a sensor with ``measure_block(system, block) ->
{column: values}`` gets a :class:`SampleBlock`, the others are asked
sample by sample as before.  Each value is computed by the same formula
as the sample-by-sample ``measure``, so the history does not depend on
the blocks (tests compare to the bit); what the block saves is Python's
overhead per sample, which on a coarse mesh costs more than its steps.
"""
from __future__ import annotations

import numpy as np


class SampleBlock:
    """Times ``t`` (k,), free coordinates ``q`` and velocities ``v`` (k, n) of k samples of one run.

    ``e`` and ``ed``, the ANCF coordinates and velocities of the whole
    mesh at each sample (k, n_e), are computed on first use and shared by
    the sensors.
    """

    def __init__(self, system, t: np.ndarray, q: np.ndarray, v: np.ndarray):
        self.system, self.t, self.q, self.v = system, t, q, v
        self._e = self._ed = None

    def __len__(self) -> int:
        return len(self.t)

    @property
    def _plain(self) -> bool:
        # ANCF nodes and no prescribed motion: e is p, the reference with the free entries set (BeamSystem.full)
        return self.system.identity and not self.system.motions

    @property
    def e(self) -> np.ndarray:
        if self._e is None:
            s = self.system
            if self._plain:
                self._e = np.repeat(s.p_ref[None, :], len(self), axis=0)
                self._e[:, s.free] = self.q
            else:
                self._e = np.array([s.ancf(q, t) for q, t in zip(self.q, self.t)])
        return self._e

    @property
    def ed(self) -> np.ndarray:
        if self._ed is None:
            s = self.system
            if self._plain:
                self._ed = np.zeros((len(self), s.p_ref.size))
                self._ed[:, s.free] = self.v
            else:
                self._ed = np.array([s.velocities(q, v, t)[1] for q, v, t in zip(self.q, self.v, self.t)])
        return self._ed


def block_energies(system, block: SampleBlock) -> dict:
    """:meth:`~skfem_crbf.model.system.BeamSystem.energies` of every sample of ``block`` (arrays)."""
    from ..model.step_data import compiled_by
    # a system class that changes energy_terms without its own block form is asked sample by sample
    if len(block) and hasattr(system, "block_energy_terms") and \
            compiled_by(type(system), "block_energy_terms", ("energy_terms",)):
        return system.block_energy_terms(block.e, block.ed, block.t)
    rows = [system.energy_terms(e, ed, t) for e, ed, t in zip(block.e, block.ed, block.t)]
    return {k: np.array([r[k] for r in rows]) for k in rows[0]} if rows else {}

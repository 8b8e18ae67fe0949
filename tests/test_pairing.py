"""The box's collision rounds (``jaxdsmc.pairing``): compacting the still-active cells between rounds changes no
candidate, no collision and no velocity (a cell's random words depend on its label and round only)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import box, cells, dynamics, pairing


def _collide(scene, state, floor):
    """One step's collisions of ``state`` (in cell order) with the compaction floor ``floor`` (traced with it)."""
    b = scene.box
    saved = pairing.FLOOR
    pairing.FLOOR = floor
    try:
        grid = cells.group(cells.cell_index(state.positions, b.sides, b.cells), b.n_cells)
        u = state.velocities[grid.order]
        vmax2 = cells.cell_max(dynamics.squared_norm(u), grid.cell, b.n_cells)
        words = (jnp.uint32(11), jnp.uint32(12))
        return jax.jit(
            lambda u: pairing.collide_cells(
                scene, u, grid, vmax2, jnp.asarray(b.dt, jnp.float64), words, jnp.float32(0.8), jnp.float32(0.0)
            )
        )(u)
    finally:
        pairing.FLOOR = saved


@pytest.mark.parametrize("dim", [2, 3])
def test_compaction_changes_no_candidate_and_no_velocity(dim):
    """The compacted levels (400 or 343 cells halving down to 64) against rounds over all cells: the same
    candidates, collisions, violations and rounds, and the same velocities: bit for bit for disks; for spheres
    to float32 rounding (their directions pass through cos and sin, which XLA:CPU evaluates a few ulp apart in a
    vector lane and in a loop's scalar tail, and a slot's lane moves with the compaction)."""
    scene = jd.Scene(
        dim=dim,
        particles=6000,
        streaming=False,
        dtype="float32",
        box=jd.Box(sides=(5.0,) * 2 if dim == 2 else (2.6,) * 3, cells=(20, 20) if dim == 2 else (7, 7, 7)),
    )
    assert len(pairing.levels(scene.box.n_cells)) >= 3
    state = box.init(scene, jax.random.key(5))
    u_all, all_cells = _collide(scene, state, 10**9)
    u_comp, compacted = _collide(scene, state, pairing.FLOOR)
    assert int(compacted.rounds) >= 10  # the rounds outlast the first level: the compacted levels run
    for field in ("candidates", "accepted", "violations", "rounds"):
        assert int(getattr(compacted, field)) == int(getattr(all_cells, field)), field
    if dim == 2:
        assert np.array_equal(np.asarray(u_comp), np.asarray(u_all))
    else:
        assert np.allclose(np.asarray(u_comp), np.asarray(u_all), rtol=1e-5, atol=1e-6)
    assert float(compacted.energy_loss) == pytest.approx(float(all_cells.energy_loss), rel=1e-12)

"""Collisions within the cells of the box over one time step: exact majorant DSMC in every cell at once.

In a cell of volume V_c holding n_c particles a pair collides at the rate beta |g| V / ((N - 1) V_c)
(docs/box.md, "Collision rate": with l = 1 each simulated particle carries sigma^(d-1) = V / N; the N - 1
makes the mean rate of a particle exactly the Boltzmann rate beta <|g|> for uniformly placed particles, whose
count of partners in a cell is binomial, and makes one cell the homogeneous engine's beta |g| / (N - 1)).
The positions are frozen during the collisions of a step (the splitting of DSMC), so within a cell the
collisions are a homogeneous majorant process, and this module samples it exactly:

- the cell's candidate rate is R_c = n_c (n_c - 1) / 2 x beta g_max,c V / ((N - 1) V_c) with the bound
  g_max,c = 2 max_i |u_i| over the cell (|g| <= |u_i| + |u_j|); a candidate is a uniformly random pair of
  distinct particles of the cell, accepted with |g| / g_max,c;
- candidates follow each other after exponential waiting times at the current R_c, in every cell at once:
  one round draws the next candidate of every cell whose clock has not passed the step's duration. A
  collision that makes a particle faster than the bound raises the bound before the next waiting time is
  drawn (a predictable majorant), so the process is exact, with any number of collisions of a particle in a
  step (no time counter's rounding, no limit on repeated collisions).

The rounds run over compacted arrays of the cells still active (``collide_cells``): a round costs O(active
cells), not O(cells), and the step ends when the last cell's clock has passed the step (the rounds are about the
largest candidate count of a cell). Cells are disjoint, so a round's pairs never share a particle. A cell's random
numbers are drawn by its label and its round, so they do not depend on the compaction.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax import lax

from jaxdsmc.cells import CellList
from jaxdsmc.collision import impulse
from jaxdsmc.dynamics import ordered_sum
from jaxdsmc.rng import threefry2x32, uniform_open
from jaxdsmc.state import pytree

F64 = jnp.float64


@pytree
class CellCollisions:
    """The outcome of one step's collisions (not carried): candidates, accepted collisions, candidates whose
    |g| exceeded the bound (round-off only; counted and the bound raised), the kinetic energy lost (stored
    units, float64) and the rounds the step took."""

    candidates: jax.Array
    accepted: jax.Array
    violations: jax.Array
    energy_loss: jax.Array
    rounds: jax.Array


def _offset(words: jax.Array, n: jax.Array) -> jax.Array:
    """floor(w n / 2^32) for uint32 words and counts n (multiply-shift): uniform in [0, n) to n / 2^32."""
    return ((words.astype(jnp.uint64) * n.astype(jnp.uint64)) >> jnp.uint64(32)).astype(jnp.int32)


#: Each compaction keeps at most this fraction of the slots (the next level's static size), down to ``FLOOR``.
SHRINK = 2
#: The smallest compacted size: below it a compaction costs more than the rounds it saves.
FLOOR = 64


def levels(slots: int) -> list[int]:
    """The static sizes of the compaction levels for ``slots`` cells: slots, slots / 2, ... down to ``FLOOR``."""
    sizes = [slots]
    while sizes[-1] // SHRINK >= FLOOR:
        sizes.append(sizes[-1] // SHRINK)
    return sizes


def collide_cells(
    scene, u: jax.Array, cells: CellList, vmax2: jax.Array, dtau: jax.Array, key: tuple, alpha, g_c
) -> tuple[jax.Array, CellCollisions]:
    """Collide the particles ``u`` (N, d), sorted by cell, for the internal time ``dtau``.

    The cells that hold a pair are gathered into slots (at most min(C, N / 2)); every round draws the next
    candidate of every slot whose clock has not passed ``dtau``. The slots are compacted whenever the active
    ones fit into half of them (static sizes ``levels``: one ``while_loop`` per level), so the rounds' work
    follows the active cells (measured in benchmarks/design/box_levers.py, docs/performance.md "The box"). The six
    random words of a slot's next round are drawn at the end of the round before and carried (a loop carry is
    computed once; a value read by several fusions is recomputed by each of them on XLA:CPU), the velocities
    are gathered and scattered per component (no concatenations), and the tallies are kept per slot and
    summed when a slot leaves (no reduction per round).

    Parameters
    ----------
    scene : Scene
        A scene with a box (its cell count and rate).
    u : (N, d) array
        Stored velocities in cell order (``cells.order`` applied).
    cells : CellList
        The grouping of ``u``.
    vmax2 : (C,) array
        Per-cell bound of max |u|^2 (``cells.cell_max``).
    dtau : () float64
        Duration of the step in internal time.
    key : (k0, k1)
        uint32 key words of the step: the round r of cell c draws Threefry of (c + C b, r), b = 0, 1, 2.
    alpha, g_c
        Restitution parameters (``jaxdsmc.restitution``).
    """
    n, d = u.shape
    n_cells = scene.box.n_cells
    dtype = u.dtype
    eps = jnp.finfo(dtype).eps
    count, start, cell_ids = cells.count, cells.start, jnp.arange(n_cells, dtype=jnp.uint32)
    slots = min(n_cells, n // 2)
    if slots < n_cells:
        # at most N / 2 cells hold a pair: the rounds run over those, not over all cells
        held = count >= 2
        slot = jnp.where(held, jnp.cumsum(held) - 1, slots)
        cell_ids = jnp.full((slots,), n_cells, jnp.uint32).at[slot].set(cell_ids, mode="drop")
        used = cell_ids < n_cells
        safe = jnp.where(used, cell_ids, 0)
        count, start = jnp.where(used, count[safe], 0), start[safe]
        vmax2 = jnp.where(used, vmax2[safe], 0)
    n_c = count.astype(F64)  # (an int32 n_c (n_c - 1) overflows from 46342 particles in a cell)
    k0, k1 = key

    def draw(ids, r):
        counters = ids[None, :] + jnp.uint32(n_cells) * jnp.arange(3, dtype=jnp.uint32)[:, None]
        return threefry2x32(k0, k1, counters, r + 0 * counters)

    zero = jnp.zeros(count.shape, jnp.int32)
    w0, w1 = draw(cell_ids, jnp.uint32(0))
    slot_state = {
        "ids": cell_ids,
        "count": count,
        "start": start,
        "pair_rate": (scene.beta * n_cells / (n - 1)) * (n_c * (n_c - 1) / 2),
        "vmax2": vmax2,
        "clock": jnp.where(count >= 2, 0.0, jnp.inf).astype(F64),
        "w0": w0,
        "w1": w1,
        "candidates": zero,
        "accepted": zero,
        "violations": zero,
        "energy_loss": jnp.zeros(count.shape, F64),
    }
    comps = tuple(u[:, a] for a in range(d))

    def body(carry):
        comps, sl, r = carry
        w0, w1 = sl["w0"], sl["w1"]
        count, vmax2 = sl["count"], sl["vmax2"]
        wait = -jnp.log(uniform_open(w0[0], F64))
        r_c = sl["pair_rate"] * 2 * jnp.sqrt(vmax2.astype(F64) * (1 + 16 * eps))
        clock = sl["clock"] + jnp.where(r_c > 0, wait / jnp.where(r_c > 0, r_c, 1.0), jnp.inf)
        active = clock < dtau
        first = _offset(w1[0], count)
        second = (first + 1 + _offset(w0[1], jnp.maximum(count - 1, 1))) % jnp.maximum(count, 1)
        # inactive slots read a valid row and write nothing
        i = jnp.where(active, (sl["start"] + first).astype(jnp.uint32), jnp.uint32(0))
        j = jnp.where(active, (sl["start"] + second).astype(jnp.uint32), jnp.uint32(0))
        pi = [c.at[i].get(mode="promise_in_bounds") for c in comps]
        pj = [c.at[j].get(mode="promise_in_bounds") for c in comps]
        g = [a - b for a, b in zip(pi, pj, strict=True)]
        g2 = sum(x * x for x in g)
        gmax2 = 4 * vmax2 * (1 + 16 * eps)
        accept_u = uniform_open(w1[1], dtype)
        accepted = active & (accept_u * accept_u * gmax2 < g2)
        violated = active & (g2 > gmax2)
        directions = jnp.stack([uniform_open(w, dtype) for w in (w0[2], w1[2])[: d - 1]])
        delta, loss = impulse(jnp.stack(g, axis=-1), directions, alpha, scene.restitution, g_c)
        delta = [jnp.where(accepted, delta[:, a], 0) for a in range(d)]
        new_i = [a - b for a, b in zip(pi, delta, strict=True)]
        new_j = [a + b for a, b in zip(pj, delta, strict=True)]
        drop_i, drop_j = jnp.where(accepted, i, jnp.uint32(n)), jnp.where(accepted, j, jnp.uint32(n))
        comps = tuple(
            c.at[drop_i].set(a, mode="drop", unique_indices=True).at[drop_j].set(b, mode="drop", unique_indices=True)
            for c, a, b in zip(comps, new_i, new_j, strict=True)
        )
        new2 = jnp.maximum(sum(x * x for x in new_i), sum(x * x for x in new_j))
        r = r + jnp.uint32(1)
        w0, w1 = draw(sl["ids"], r)
        sl = sl | {
            "vmax2": jnp.maximum(vmax2, jnp.where(accepted, new2, jnp.where(violated, g2 / 4, 0))),
            "clock": clock,
            "w0": w0,
            "w1": w1,
            "candidates": sl["candidates"] + active,
            "accepted": sl["accepted"] + accepted,
            "violations": sl["violations"] + violated,
            "energy_loss": sl["energy_loss"] + jnp.where(accepted, loss, 0).astype(F64),
        }
        return comps, sl, r

    tallied = ("candidates", "accepted", "violations", "energy_loss")
    totals = {k: jnp.zeros((), F64 if k == "energy_loss" else jnp.int64) for k in tallied}

    def flush(totals, sl, leaving):
        return {
            k: totals[k]
            + (
                ordered_sum(jnp.where(leaving, sl[k], 0))
                if k == "energy_loss"
                else jnp.sum(jnp.where(leaving, sl[k], 0), dtype=jnp.int64)
            )
            for k in tallied
        }

    sizes = levels(slots)
    r = jnp.uint32(0)
    for level in range(len(sizes)):
        below = sizes[level + 1] if level + 1 < len(sizes) else 0

        def more(carry, below=below):
            return jnp.sum(carry[1]["clock"] < dtau) > below

        comps, slot_state, r = lax.while_loop(more, body, (comps, slot_state, r))
        if below:
            # the active slots (at most ``below``) to the front of arrays of size ``below``, in slot order
            active = slot_state["clock"] < dtau
            totals = flush(totals, slot_state, ~active)
            slot = jnp.where(active, jnp.cumsum(active) - 1, below)
            slot_state = {
                k: jnp.zeros(v.shape[:-1] + (below,), v.dtype).at[..., slot].set(v, mode="drop")
                for k, v in slot_state.items()
            }
            slot_state["clock"] = jnp.where(jnp.arange(below) < jnp.sum(active), slot_state["clock"], jnp.inf)
    totals = flush(totals, slot_state, jnp.ones((sizes[-1],), bool))
    tally = CellCollisions(**totals, rounds=r.astype(jnp.int64))
    return jnp.stack(comps, axis=-1), tally

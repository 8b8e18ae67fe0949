"""A counting placement into cells, measured against the sort of ``jaxdsmc.cells.group`` and not adopted
(benchmarks/design/box_levers.py, docs/performance.md "The box"): ``regroup`` places every particle by the cells it
crossed in one step, from the cell order the previous step left, in O(N) (a scatter-add of the counts per new cell
and displacement class, an exclusive prefix over them, a look-back over the particles of the same old cell, a
sort of the few particles that moved farther), with the sort as its exact fallback. It gives the same cells,
counts and offsets as ``group`` (the particles within a cell in another order). On the shared 2-core machine
(benchmarks/results/box_levers.json) it was faster than the sort only at N = 10^5 in d = 2 (9.1 against 12.4 ms
at load 10-12), slower at 10^6 (184 against 142 ms) and in d = 3 (14.5 against 11.6 ms).

Cited by: docs/performance.md, "The box", and docs/box.md, "Design measurements".
Decided: not adopted: faster than the sort only at N = 10^5 in d = 2.
Stored results: benchmarks/results/box_levers.json.
Run time: none of its own: a module, which box_levers.py imports and times.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from jax import lax

from jaxdsmc import _pairs
from jaxdsmc.cells import CellList, group

#: Along each axis, the cells a particle may cross in one step and still be placed by its displacement class
#: (``regroup``), by dimension; the particles that move farther are placed by a sort of their own.
REACH = {2: 2, 3: 1}
#: The most far movers ``regroup`` sorts on their own, as a fraction of N, by dimension (more send the step to
#: ``group``'s sort).
FAR_FRACTION = {2: 1 / 16, 3: 1 / 3}
#: The longest look-back (particles of one old cell) ``regroup`` compares; cells more crowded than this are
#: grouped by the sort (``group``).
MAX_WINDOW = 64


def window(n: int, n_cells: int) -> int:
    """The look-back of ``regroup`` for N particles in C cells: the old cells' largest count minus one, with the
    Poisson count's mean mu = N / C exceeded by 6 sqrt(mu) + 6 (a count beyond it sends the step to the sort)."""
    mu = n / n_cells
    return math.ceil(mu + 6 * math.sqrt(mu) + 6)


def _axis_cells(r: jax.Array, sides: tuple[float, ...], cells: tuple[int, ...]) -> list[jax.Array]:
    """The cell of positions ``r`` (N, d) along each axis (int32), as ``cell_index`` assigns it."""
    return [
        jnp.minimum((r[..., a] * (n / side)).astype(jnp.int32), n - 1)
        for a, (side, n) in enumerate(zip(sides, cells, strict=True))
    ]


def _linear(coords: list[jax.Array], cells: tuple[int, ...]) -> jax.Array:
    label = jnp.zeros_like(coords[0])
    for c, n in zip(coords, cells, strict=True):
        label = label * n + c
    return label


def regroup(
    previous: jax.Array,
    r: jax.Array,
    sides: tuple[float, ...],
    cells: tuple[int, ...],
    *,
    reach: int | None = None,
    far_fraction: float | None = None,
) -> CellList:
    """``group(cell_index(r))`` for particles stored in the cell order of their ``previous`` positions, in O(N)
    (a counting placement) wherever that is exact, else by ``group``'s sort; the same cells, counts and offsets
    as ``group``, the particles within a cell in another order.

    A particle's displacement class is its move in cells along each axis (modulo the box), if within
    [-REACH, REACH] on every axis. The particles of new cell L with class q all come from the one old cell
    L - q, so a new cell lists them class by class (the offset of class q is a sum of the old cells' counts
    per class, rolled over the grid), within a class in their stored order (the rank among the earlier
    particles of the same old cell and class: a look-back over ``window`` positions), and after them the
    particles that moved farther, in the order of their labels (a sort of at most N / 16 of them).
    The sort serves instead where this is not exact: particles not stored in cell order (the first step),
    an old cell of more than ``window`` + 1 particles, more than N / 16 far movers.
    """
    n, d = r.shape
    n_cells = math.prod(cells)
    look = window(n, n_cells)
    new_c = _axis_cells(r, sides, cells)
    label = _linear(new_c, cells)
    if look > MAX_WINDOW or n < 2:
        return group(label, n_cells)
    old_c = _axis_cells(previous, sides, cells)
    old_label = _linear(old_c, cells)
    reach = REACH[d] if reach is None else reach
    width = 2 * reach + 1
    classes = width**d
    q = jnp.zeros_like(label)
    far = jnp.zeros(label.shape, bool)
    for a in range(d):
        moved = (new_c[a] - old_c[a] + cells[a]) % cells[a]
        delta = jnp.where(moved <= reach, moved, moved - cells[a])
        far = far | (delta < -reach)
        q = q * width + (delta + reach)
    q = jnp.where(far, classes, q)
    # counts per (new cell, class), the far movers last: their exclusive prefix sum is every group's offset
    groups = _pairs.segment_sum(jnp.ones((n,), jnp.int32), label * (classes + 1) + q, n_cells * (classes + 1))
    groups = groups.reshape(n_cells, classes + 1)
    if n < 2**24:  # the exclusive prefix along the classes as a product with a triangle: exact below 2^24
        triangle = jnp.triu(jnp.ones((classes + 1, classes + 1), jnp.float32), 1)
        before = jnp.dot(groups.astype(jnp.float32), triangle, precision=lax.Precision.HIGHEST).astype(jnp.int32)
    else:
        before = jnp.cumsum(groups, axis=1) - groups
    count = before[:, -1] + groups[:, -1]
    start = jnp.cumsum(count) - count
    base = (start[:, None] + before).reshape(-1)
    # rank among the earlier particles of the same old cell and class (stored order: they are within ``look``)
    wide = n_cells * (classes + 1) >= 2**31
    key = old_label.astype(jnp.int64 if wide else jnp.int32) * (classes + 1) + q
    padded = jnp.concatenate([jnp.full((look,), -1, key.dtype), key])
    rank = sum((lax.slice_in_dim(padded, look - s, look - s + n) == key).astype(jnp.int32) for s in range(1, look + 1))
    group_of = (label * (classes + 1) + q).astype(jnp.uint32)
    near_pos = _pairs.take_rows(base, group_of) + rank
    # the far movers: compacted, sorted by (label, index), placed after the near ones of their cell
    cap = min(n, max(64, int(n * (FAR_FRACTION[d] if far_fraction is None else far_fraction))))
    bits = max(1, (n - 1).bit_length())
    key_type = jnp.uint64 if bits + max(1, (n_cells - 1).bit_length()) > 32 else jnp.uint32
    # each far mover's slot: the far movers before it, counted in 32-bit masks (a prefix sum over N / 32 words)
    bit = jnp.arange(32, dtype=jnp.uint32)
    masks = jnp.pad(far, (0, -n % 32)).reshape(-1, 32).astype(jnp.uint32)
    masks = sum(masks[:, b] << jnp.uint32(b) for b in range(32))
    per_word = lax.population_count(masks).astype(jnp.int32)
    total_far = jnp.sum(per_word)
    earlier = (jnp.cumsum(per_word) - per_word)[:, None] + lax.population_count(
        masks[:, None] & ((jnp.uint32(1) << bit) - jnp.uint32(1))
    ).astype(jnp.int32)
    slot = jnp.where(far, earlier.reshape(-1)[:n], cap)
    index = jnp.arange(n, dtype=key_type)
    far_keys = (
        jnp.full((cap,), jnp.iinfo(key_type).max, key_type)
        .at[slot]
        .set((label.astype(key_type) << key_type(bits)) | index, mode="drop")
    )
    far_keys = lax.sort(far_keys)
    far_index = (far_keys & key_type((1 << bits) - 1)).astype(jnp.uint32)
    far_label = jnp.minimum(far_keys >> key_type(bits), key_type(n_cells - 1)).astype(jnp.uint32)
    far_count = groups[:, classes]
    far_first = base.reshape(n_cells, classes + 1)[:, classes] - (jnp.cumsum(far_count) - far_count)
    far_pos = _pairs.take_rows(far_first, far_label) + jnp.arange(cap, dtype=jnp.int32)
    far_pos = jnp.where(jnp.arange(cap) < total_far, far_pos, n)
    order = jnp.zeros((n,), jnp.uint32)
    order = order.at[jnp.where(far, n, near_pos)].set(index.astype(jnp.uint32), mode="drop", unique_indices=True)
    order = order.at[far_pos].set(far_index, mode="drop", unique_indices=True)
    exact = (
        jnp.all(old_label[1:] >= old_label[:-1])
        & jnp.all(old_label[look + 1 :] != old_label[: n - look - 1])
        & (total_far <= cap)
    )
    fast = CellList(
        order=order, cell=_pairs.take_rows(label, order).astype(jnp.uint32), count=count, start=start.astype(jnp.int32)
    )

    # the sort where the placement is not exact: a loop of at most one pass, so that under vmap the sort runs only
    # when some walker needs it (a cond would become a select and sort every step). The label enters the sort
    # plus the pass count (0), a value of the loop: XLA would hoist a sort of the loop-invariant label out of
    # the loop and run it every step.
    def fallback(carry):
        _, passes, _ = carry
        return jnp.zeros((), bool), passes + 1, group(label + passes, n_cells)

    return lax.while_loop(lambda carry: carry[0], fallback, (~exact, jnp.zeros((), jnp.int32), fast))[2]

"""The cells of the periodic box: positions wrapped into the box, each particle's cell, the particles grouped
by cell (a counting layout from one sort of packed keys) and the per-cell speed bounds.

Grouping is the step's only O(N log N) part. The alternatives were measured on the 2-core CPU machine
(``benchmarks/design/box_cells.py``, docs/box.md "Design measurements"): a sort of one packed key (cell above
index) costs a fourth to a seventh of ``argsort`` (a two-operand sort); a 32-bit key is no faster than a 64-bit
one (it is used where the labels fit, for its memory), nearly sorted input no cheaper; the counts and offsets
(a scatter-add and a prefix sum over the cells) cost 2-4% of the sort.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax import lax

from jaxdsmc import _pairs
from jaxdsmc.state import pytree


def wrap(r: jax.Array, sides: jax.Array) -> jax.Array:
    """Positions folded into [0, L_a) along each axis (periodic box): the remainder of r / L (exact in floating
    point, with the sign of r), plus L where negative, which can round up to L itself (a tiny negative r): that
    is 0 on the circle. (``r - L floor(r / L)`` left positions below 0 in float32 where r / L rounds onto an
    integer.)"""
    r = lax.rem(r, jnp.broadcast_to(sides, r.shape).astype(r.dtype))
    r = jnp.where(r < 0, r + sides, r)
    return jnp.where(r >= sides, r - sides, r)


def cell_index(r: jax.Array, sides: tuple[float, ...], cells: tuple[int, ...]) -> jax.Array:
    """The linear cell label (int32, axis 0 slowest) of positions ``r`` (N, d) in [0, L_a)."""
    label = jnp.zeros(r.shape[:-1], jnp.int32)
    for a, (side, n) in enumerate(zip(sides, cells, strict=True)):
        # r < L, but r n / L may round to n: that position belongs to the last cell
        c = jnp.minimum((r[..., a] * (n / side)).astype(jnp.int32), n - 1)
        label = label * n + c
    return label


@pytree
class CellList:
    """The particles grouped by cell (not carried): ``order`` the permutation that sorts them by cell (uint32),
    ``cell`` the cell of each sorted particle (uint32), ``count`` and ``start`` per cell (int32)."""

    order: jax.Array
    cell: jax.Array
    count: jax.Array
    start: jax.Array


def group(label: jax.Array, n_cells: int) -> CellList:
    """Group particles by their cell ``label`` (N,): one sort of the packed keys (cell << bits | index), in a
    32-bit word where both fit, then the counts (scatter-add) and the offsets (prefix sum)."""
    n = label.shape[-1]
    bits = max(1, (n - 1).bit_length())
    wide = bits + max(1, (n_cells - 1).bit_length()) > 32
    key_type = jnp.uint64 if wide else jnp.uint32
    index = jnp.arange(n, dtype=key_type)
    keys = lax.sort((label.astype(key_type) << key_type(bits)) | index)
    order = (keys & key_type((1 << bits) - 1)).astype(jnp.uint32)
    cell = (keys >> key_type(bits)).astype(jnp.uint32)
    count = _pairs.segment_sum(jnp.ones((n,), jnp.int32), label, n_cells)
    start = jnp.cumsum(count) - count
    return CellList(order=order, cell=cell, count=count, start=start.astype(jnp.int32))


def cell_max(values: jax.Array, cell: jax.Array, n_cells: int) -> jax.Array:
    """max over the particles of each cell of ``values`` (N,) >= 0 (0 for an empty cell)."""
    return _pairs.scatter_max(jnp.zeros((n_cells,), values.dtype), cell, values)

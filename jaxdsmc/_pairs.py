"""Reading and writing the velocities of the candidate pairs: the gather and scatter of the collision step.

Under ``vmap`` over walkers, XLA's batched gather and scatter index with (walker, particle) coordinate
pairs, built by a concatenation per step. These versions batch instead by flattening the walkers into one
array of rows and offsetting the labels (one 1-D index per row), which XLA:CPU runs faster. The float
versions carry their own forward-mode rules (``custom_jvp``): both are linear in the table and the rows, so
the tangent is the same gather or scatter applied to the tangents, written with plain indexing, which JAX
transposes for reverse mode. So ``jax.jvp`` and ``jax.grad`` work through them as through the plain
operations. Labels are uint32 (no wrap-around of negative indices to handle); for ``put`` and
``scatter_max`` a label >= N drops its write.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def _flat(u, index, axis_size, in_batched, ghosts):
    u_b, i_b = in_batched
    if not u_b:
        u = jnp.broadcast_to(u, (axis_size, *u.shape))
    if not i_b:
        index = jnp.broadcast_to(index, (axis_size, *index.shape))
    if u.ndim == 2:  # a table of scalars: rows of one element
        u = u[..., None]
    n = u.shape[1]
    offset = (jnp.arange(axis_size, dtype=jnp.uint32) * jnp.uint32(n)).reshape((-1,) + (1,) * (index.ndim - 1))
    flat = index + offset
    if ghosts:  # out of range for every walker, so that the write is dropped
        flat = jnp.where(index < jnp.uint32(n), flat, jnp.uint32(axis_size * n))
    return u.reshape(-1, u.shape[-1]), flat, u.shape


def _rows_get(table, index):
    """table[index] for a 2-D table (M, d) and a 1-D index: rows (len, d), as a bare XLA gather."""
    dn = jax.lax.GatherDimensionNumbers(offset_dims=(1,), collapsed_slice_dims=(0,), start_index_map=(0,))
    return jax.lax.gather(
        table, index[:, None], dn, (1, table.shape[1]), mode=jax.lax.GatherScatterMode.PROMISE_IN_BOUNDS
    )


def _rows_set(table, index, rows, mode):
    """table with rows ``index`` set to ``rows`` (len, d), as a bare XLA scatter (distinct labels)."""
    dn = jax.lax.ScatterDimensionNumbers(
        update_window_dims=(1,), inserted_window_dims=(0,), scatter_dims_to_operand_dims=(0,)
    )
    return jax.lax.scatter(table, index[:, None], rows, dn, indices_are_sorted=False, unique_indices=True, mode=mode)


def _take_plain(u, index):
    return u.at[index].get(mode="promise_in_bounds")


@jax.custom_batching.custom_vmap
def _take(u, index):
    return _take_plain(u, index)


def take_rows(table: jax.Array, index: jax.Array) -> jax.Array:
    """table[index] without a gradient rule (integer tables)."""
    return _take(table, index)


@_take.def_vmap
def _take_vmap(axis_size, in_batched, u, index):
    flat_u, flat_i, _ = _flat(u, index, axis_size, in_batched, False)
    if u.ndim == (2 if in_batched[0] else 1):  # a table of scalars
        return flat_u[:, 0].at[flat_i].get(mode="promise_in_bounds"), True
    rows = _rows_get(flat_u, flat_i.reshape(-1))
    return rows.reshape(*flat_i.shape, flat_u.shape[-1]), True


@jax.custom_jvp
def _take_d(u, index):
    return _take(u, index)


@_take_d.defjvp
def _take_jvp(primals, tangents):
    u, index = primals
    return _take(u, index), _take_plain(tangents[0], index)


def take(u: jax.Array, index: jax.Array) -> jax.Array:
    """u[index] for u (N, d) and distinct uint32 labels ``index`` (..., all < N): (..., d)."""
    return _take_d(u, index)


def _put_plain(u, index, values, ghosts):
    if ghosts:
        n = u.shape[-2]
        return u.at[jnp.where(index < jnp.uint32(n), index, jnp.uint32(n))].set(
            values, mode="drop", unique_indices=True
        )
    return u.at[index].set(values, mode="promise_in_bounds", unique_indices=True)


def _make_put(ghosts: bool):
    @jax.custom_batching.custom_vmap
    def put_v(u, index, values):
        return _put_plain(u, index, values, ghosts)

    @put_v.def_vmap
    def _put_vmap(axis_size, in_batched, u, index, values):
        flat_u, flat_i, shape = _flat(u, index, axis_size, in_batched[:2], ghosts)
        if not in_batched[2]:
            values = jnp.broadcast_to(values, (axis_size, *values.shape))
        mode = jax.lax.GatherScatterMode.FILL_OR_DROP if ghosts else jax.lax.GatherScatterMode.PROMISE_IN_BOUNDS
        out = _rows_set(flat_u, flat_i.reshape(-1), values.reshape(-1, values.shape[-1]), mode)
        return out.reshape(shape), True

    @jax.custom_jvp
    def put_d(u, index, values):
        return put_v(u, index, values)

    @put_d.defjvp
    def put_jvp(primals, tangents):
        u, index, values = primals
        return put_v(u, index, values), _put_plain(tangents[0], index, tangents[2], ghosts)

    return put_d


_PUT = {flag: _make_put(flag) for flag in (False, True)}


def put(u: jax.Array, index: jax.Array, values: jax.Array, ghosts: bool) -> jax.Array:
    """u with the rows ``index`` (distinct uint32 labels) set to ``values`` (..., d); with ``ghosts``
    the labels >= N are dropped."""
    return _PUT[ghosts](u, index, values)


@jax.custom_batching.custom_vmap
def _scatter_max(table, index, values):
    n = jnp.uint32(table.shape[0])
    return table.at[jnp.where(index < n, index, n)].max(values, mode="drop")


@_scatter_max.def_vmap
def _scatter_max_vmap(axis_size, in_batched, table, index, values):
    flat_t, flat_i, shape = _flat(table, index, axis_size, in_batched[:2], True)
    if not in_batched[2]:
        values = jnp.broadcast_to(values, (axis_size, *values.shape))
    out = flat_t[:, 0].at[flat_i.reshape(-1)].max(values.reshape(-1), mode="drop")
    return out.reshape(shape[:2]), True


def scatter_max(table: jax.Array, index: jax.Array, values: jax.Array) -> jax.Array:
    """table with table[index] = max(table[index], values) (repeated labels allowed; labels >= N dropped)."""
    return _scatter_max(table, index, values)


def _segment_sum_plain(values, labels, segments):
    return jax.ops.segment_sum(values, labels, num_segments=segments)


def _make_segment_sum(segments: int):
    @jax.custom_batching.custom_vmap
    def seg(values, labels):
        return _segment_sum_plain(values, labels, segments)

    @seg.def_vmap
    def _seg_vmap(axis_size, in_batched, values, labels):
        if not in_batched[0]:
            values = jnp.broadcast_to(values, (axis_size, *values.shape))
        if not in_batched[1]:
            labels = jnp.broadcast_to(labels, (axis_size, *labels.shape))
        offset = (jnp.arange(axis_size, dtype=labels.dtype) * segments).reshape((-1,) + (1,) * (labels.ndim - 1))
        flat = _segment_sum_plain(
            values.reshape(-1, *values.shape[labels.ndim :]), (labels + offset).reshape(-1), axis_size * segments
        )
        return flat.reshape(axis_size, segments, *values.shape[labels.ndim :]), True

    return seg


_SEGMENT_SUMS: dict[int, object] = {}


def segment_sum(values: jax.Array, labels: jax.Array, segments: int) -> jax.Array:
    """Sums of ``values`` (n, ...) over the int32 ``labels`` (n,) in [0, segments): (segments, ...), batched
    over walkers by offsetting the labels (one flat scatter-add instead of (walker, label) coordinates)."""
    if segments not in _SEGMENT_SUMS:
        _SEGMENT_SUMS[segments] = _make_segment_sum(segments)
    return _SEGMENT_SUMS[segments](values, labels)

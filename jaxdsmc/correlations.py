"""Green-Kubo flux correlations, with the modified flux left open until the analysis: the collective
correlation (J'(t), Eq. 26 of the seed paper), its self part (J1(t), Eq. 29) and the speed histogram, for
every flux the scene asks for (``jaxdsmc.fluxes``: a flux is a small spec, a(v) and the origin features b_f(v)).

Because the modified flux Phi(c) = sum_f w_f(|c|) b_f(v) is only known after the run (the weights depend on the
fitted distribution), the time origins are recorded *per speed bin*,

    C_bf(t) = < sum_comp A_comp(t) B_comp,bf(0) >,   A = sum_i a(v_i),   B_bf = sum_{i: |v_i| in bin b} b_f(v_i),

so that <A(t) sum_j Phi(c_j(0))> = sum_bf w_f(c_b) C_bf(t) for any psi chosen afterwards. The self part
(``jaxdsmc._self_part``) needs the one-particle flux features ``own`` g_h(v); at t = 0 the equal-time sums
S0_bhf = < sum_{i in b} sum_comp g_h(v_i) b_f(v_i) > use every particle (the exact identities J1(0) = v0^2 / 2
and <S_x Phi_kappa,x> = (d+2)(1 + 2 a2)/4).

Sampling is exact in real time: A is kept current in O(K) per step from the colliding pairs (the step
sums named ``flux:<name>``), each step's collision instant and A are recorded, and at every fold the lag
points t_o + k dt of all active time origins that fell in the sweep read A from the records. Time origins
are the folded states (O(N) work there), at the fold instant, each weighted by its holding time so that the
origins weigh states by time. An origin keeps its A(t_o + k dt) series in the ring and is
contracted with its B once, when its slot is reused (``contract``); the analysis contracts the origins
still in the ring. Memory is fixed (ring buffers), accumulators are float64. The ring, the histogram and the
self-part timing are shared by the fluxes.
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import replace as _replace

import jax
import jax.numpy as jnp
from jax import lax

from jaxdsmc import _pairs, _validate, dynamics
from jaxdsmc._self_part import SelfCorrelation, SelfFlux, SelfPart
from jaxdsmc._validate import BadInput
from jaxdsmc.fluxes import HEAT, SHEAR, Flux, components, cubic, traceless, traceless_components
from jaxdsmc.observables import window_block
from jaxdsmc.state import pytree

__all__ = [
    "HEAT",
    "SHEAR",
    "Collective",
    "CorrelationCarry",
    "EqualTimeBlocks",
    "Flux",
    "FluxCorrelation",
    "Origins",
    "SelfFlux",
    "SelfPart",
    "components",
    "cubic",
    "traceless",
    "traceless_components",
]

F64 = jnp.float64


@pytree
class Origins:
    """The ring of time origins (shared by the fluxes) and the lag weights of the finished ones.

    t, w: time and weight of each slot's origin; k: lag points reached; on: still collecting;
    count: origins taken; overflow: lag points missed (the ring or ``per_fold`` too small);
    W: sum over finished origins of w at each lag reached; SW: sum of all origin weights.
    """

    t: jax.Array
    w: jax.Array
    k: jax.Array
    on: jax.Array
    count: jax.Array
    overflow: jax.Array
    W: jax.Array
    SW: jax.Array


@pytree
class Collective:
    """The collective correlation of one flux.

    a: A = sum_i a(v_i) now, a0: at the last fold (stored units); rec_a: A after each step of the sweep;
    o_a: A at the lag points of each origin in the ring, o_b: its binned features B (bins, F, n_comp);
    C[k, b, f] = sum_o w_o sum_comp A_o(k) B_o,bf over the finished origins; SA[k] = sum_o w_o A_o(k),
    SB = sum_o w_o B_o (for the mean subtraction); S0[b, h, f]: equal-time self sums (module docstring).
    """

    a: jax.Array
    a0: jax.Array
    rec_a: jax.Array
    o_a: jax.Array
    o_b: jax.Array
    C: jax.Array
    SA: jax.Array
    SB: jax.Array
    S0: jax.Array


@pytree
class EqualTimeBlocks:
    """The equal-time sums of the decorrelated origins (``FluxCorrelation(renewed=True)``) per block of the
    averaging window [start, end), ``FluxCorrelation.blocks`` blocks of equal length: their error bars come
    from the scatter between time blocks of the whole ensemble, since the renewed replicas share particles
    and are not independent of each other (docs/shear.md, "Verdict").

    end: the window's end; SW[blk]: origin weights; per flux (in the order of ``FluxCorrelation.fluxes``) a
    tuple (C0, SA0, SB, S0) of the lag-0 sums of ``Collective``:
    C0[blk, b, f] = sum_o w_o sum_comp A_o(0) B_o,bf, SA0[blk] = sum_o w_o A_o(0), SB and S0 as there.
    """

    end: jax.Array
    SW: jax.Array
    parts: tuple


@pytree
class CorrelationCarry:
    """The carry of ``FluxCorrelation``: settings (window start, bin width ``dv``), the step records
    (fold time t0, steps since, collision times), the origin ring, the speed histogram H of the folded states
    in the window (weighted by their holding times, summing to HW; the sample of the distribution fit), the
    weighted count F of particles faster than the last bin (counted in it), and per flux (in the order of
    ``FluxCorrelation.fluxes``) the collective and self parts. With natural origins the histogram's states are
    the origins (HW = SW); the decorrelated origins (``renewed``) come once per window, too few for the fit of
    psi (its tail: <S_x Phi_kappa,x> was 28% off at N = 200), so their histogram takes every fold instead, whose
    one-particle distribution the renewals keep."""

    start: jax.Array
    dv: jax.Array
    t0: jax.Array
    step: jax.Array
    rec_t: jax.Array
    origins: Origins
    H: jax.Array
    HW: jax.Array
    F: jax.Array
    collective: tuple
    own: SelfPart | None
    own_fluxes: tuple
    blocks: EqualTimeBlocks | None


def _steps_between_folds(scene) -> int:
    """The steps of a sweep between two folds, whose records a fold reads: a box folds after every step."""
    return scene.steps_per_fold if scene.box is None else 1


def _holding_time(scene, state, omega0):
    """The weight of a time origin at a fold: the holding time of the folded state, proportional to the step's
    d tau (with the processed candidates at the run's average), so that origins weigh states by the time they
    last, not by the steps they last (a step of a fast state is short). A box folds after every time step, whose
    real duration is the box's dt, fixed (``jaxdsmc.box``)."""
    if scene.box is not None:
        return jnp.asarray(scene.box.dt, F64)
    k_eff = state.candidates.astype(F64) / jnp.maximum(state.steps, 1)
    dtau = 2 * k_eff / (scene.particles * scene.beta * 2 * jnp.sqrt(state.vmax2.astype(F64)))
    return dynamics.elapsed(scene, dtau / 2, omega0)


@dataclass(frozen=True)
class FluxCorrelation:
    """Binned Green-Kubo correlations of ``fluxes``; see the module docstring.

    Parameters
    ----------
    fluxes : the fluxes (``SHEAR``, ``HEAT``), sharing origins, bins and the self-part timing.
    lags, lag_time : lag grid t_k = k lag_time, k < lags (real time).
    bins, max_speed : speed bins over [0, max_speed * speed) (``speed`` from the run settings, the
        expected thermal speed); the last bin also holds faster particles, which are counted in ``F``.
    origins : ring of active time origins; must cover lags * lag_time of folds.
    per_fold : bound on the lag points of one origin that fall in one sweep.
    self_every, self_origins, self_lags, self_particles : the self part from every ``self_every``-th origin
        (0: only its equal-time value), a ring of ``self_origins`` of them, in ``self_lags`` lag bins over
        the same window, followed on the first ``self_particles`` particles (labels are exchangeable; the
        equal-time value uses all).
    renewed : time origins only at the renewals of the run (``renew``), not at every fold: the decorrelated
        origins of ``jaxdsmc.origins``, one per walker per renewal, each closed at the next; their equal-time
        sums are also kept per time block (``EqualTimeBlocks``, ``blocks`` of them) for the error bars.

    Notes
    -----
    In a box scene (``Scene(box=...)``) the box folds after every time step, so every step is a time origin,
    weighted by the step's duration dt; the velocities are those the box stores, relative to the box's
    centre-of-mass velocity (zero), so local flows are part of them, as in Eq. 26 of the seed paper. The box
    keeps its particles in the order of their cells, not their labels, so only the equal-time self part can
    be measured there (``self_every=0``), and the decorrelated origins (``renewed``) are not available
    (``check_box``; docs/j2.md, "In the box: local collisions").
    """

    fluxes: tuple = (SHEAR,)
    lags: int = 120
    lag_time: float = 0.05
    bins: int = 320
    max_speed: float = 8.0
    origins: int = 64
    per_fold: int = 8
    self_every: int = 32
    self_origins: int = 2
    self_lags: int = 24
    self_particles: int = 2048
    renewed: bool = False
    blocks: int = 50

    def __post_init__(self):
        if not self.fluxes or not all(isinstance(f, Flux) for f in self.fluxes):
            raise BadInput(f"FluxCorrelation.fluxes must be a non-empty tuple of Flux specs, got {self.fluxes!r}")
        for name, lo in (("lags", 2), ("bins", 4), ("origins", 1), ("per_fold", 1), ("self_every", 0), ("blocks", 1)):
            _validate.integer(f"FluxCorrelation.{name}", getattr(self, name), lo, 10**7)
        for name in ("self_origins", "self_lags", "self_particles"):
            _validate.integer(f"FluxCorrelation.{name}", getattr(self, name), 1, 10**7)
        _validate.real("FluxCorrelation.lag_time", self.lag_time, 0.0, lo_open=True)
        _validate.real("FluxCorrelation.max_speed", self.max_speed, 0.0, lo_open=True)

    @property
    def window(self) -> float:
        return self.lags * self.lag_time

    def check_box(self) -> None:
        """Refuse what a box scene cannot give (see the class docstring): a self part followed in time, which
        needs particle labels the box does not keep, and the decorrelated origins."""
        if self.renewed:
            raise BadInput("FluxCorrelation.renewed: a box scene takes its time origins at every step (renewed=False)")
        if self.self_every:
            raise BadInput(
                f"FluxCorrelation.self_every: a box scene keeps its particles in cell order, not by label, so only "
                f"the equal-time self part J1(0) is measured there: use self_every=0, got {self.self_every}"
            )

    @property
    def self_part(self) -> SelfCorrelation:
        return SelfCorrelation(
            self.self_every, self.self_origins, self.self_lags, self.self_particles, self.window, self.bins
        )

    def index(self, flux: Flux) -> int:
        """Position of ``flux`` in ``fluxes`` (and in the carry's tuples)."""
        return self.fluxes.index(flux)

    def _collective_init(self, scene, state, flux) -> Collective:
        d, f, L = scene.dim, _steps_between_folds(scene), self.origins
        c, nf, nh = flux.components(d), flux.origin_features(d), flux.own_features(d)
        a = dynamics.particle_sum(flux.flux(state.velocities))
        zeros = lambda *shape: jnp.zeros(shape, F64)  # noqa: E731
        return Collective(
            a=a,
            a0=a,
            rec_a=zeros(f, c),
            o_a=zeros(L, self.lags, c),
            o_b=zeros(L, self.bins, nf, c),
            C=zeros(self.lags, self.bins, nf),
            SA=zeros(self.lags, c),
            SB=zeros(self.bins, nf, c),
            S0=zeros(self.bins, nh, nf),
        )

    def init(self, scene, state, settings) -> CorrelationCarry:
        L, f = self.origins, _steps_between_folds(scene)
        own, own_fluxes = self.self_part.init(scene, self.fluxes) if self.self_every else (None, ())
        i32 = jnp.zeros((), jnp.int32)
        zero = jnp.zeros((), F64)
        return CorrelationCarry(
            start=settings.start,
            dv=settings.speed * self.max_speed / self.bins,
            t0=state.time,
            step=i32,
            rec_t=jnp.zeros(f, F64),
            origins=Origins(
                t=jnp.zeros(L, F64),
                w=jnp.zeros(L, F64),
                k=jnp.zeros((L,), jnp.int32),
                on=jnp.zeros((L,), bool),
                count=i32,
                overflow=i32,
                W=jnp.zeros(self.lags, F64),
                SW=zero,
            ),
            H=jnp.zeros(self.bins, F64),
            HW=zero,
            F=zero,
            collective=tuple(self._collective_init(scene, state, fl) for fl in self.fluxes),
            own=own,
            own_fluxes=own_fluxes,
            blocks=self._blocks_init(scene, settings) if self.renewed else None,
        )

    def _blocks_init(self, scene, settings) -> EqualTimeBlocks:
        d, n_blk = scene.dim, self.blocks
        parts = tuple(
            (
                jnp.zeros((n_blk, self.bins, fl.origin_features(d)), F64),
                jnp.zeros((n_blk, fl.components(d)), F64),
                jnp.zeros((n_blk, self.bins, fl.origin_features(d), fl.components(d)), F64),
                jnp.zeros((n_blk, self.bins, fl.own_features(d), fl.origin_features(d)), F64),
            )
            for fl in self.fluxes
        )
        zeros = jnp.zeros((n_blk,), F64)
        return EqualTimeBlocks(end=settings.end, SW=zeros, parts=parts)

    def _add_to_block(self, blocks, start, t, w, collective, b_bins, s0_bins) -> EqualTimeBlocks:
        """The equal-time sums of the origin at ``t`` (weight ``w``, zero if none was taken) into its block."""
        blk, _ = window_block(t, start, blocks.end, self.blocks)  # (outside the window w is 0)
        parts = []
        for part, (c0, sa0, sb, s0), b, s in zip(collective, blocks.parts, b_bins, s0_bins, strict=True):
            b = b.reshape(sb.shape[1:])
            parts.append(
                (
                    c0.at[blk].add(w * dynamics.dot_last(b, part.a0)),
                    sa0.at[blk].add(w * part.a0),
                    sb.at[blk].add(w * b),
                    s0.at[blk].add(w * s.reshape(s0.shape[1:])),
                )
            )
        return _replace(blocks, SW=blocks.SW.at[blk].add(w), parts=tuple(parts))

    def step_rows(self, scene, before, after) -> dict:
        """The change of A per candidate pair (zero where not accepted), per flux: {row name: (n_comp, K)}."""
        return {
            fl.row: (fl.flux(after[0]) + fl.flux(after[1]) - fl.flux(before[0]) - fl.flux(before[1])).T
            for fl in self.fluxes
        }

    def on_step(self, scene, carry, before, after, info, params, pairs):
        i = carry.step
        parts = []
        for fl, part in zip(self.fluxes, carry.collective, strict=True):
            a = part.a + pairs.sums[fl.row]
            parts.append(_replace(part, a=a, rec_a=part.rec_a.at[i].set(a)))
        return _replace(carry, rec_t=carry.rec_t.at[i].set(info.collision_time), step=i + 1, collective=tuple(parts))

    def _lag_points(self, scene, carry, t_fold, omega0):
        """Record A at the lag points of the active origins that fell in the finished sweep."""
        L, P, o = self.origins, self.per_fold, carry.origins
        k = o.k[:, None] + jnp.arange(P, dtype=jnp.int32)[None, :]
        t = o.t[:, None] + k * self.lag_time
        ok = o.on[:, None] & (k < self.lags) & (t <= t_fold)
        # one comparison per record, fused (the default binary search is a loop of small kernels per fold)
        n = jnp.searchsorted(carry.rec_t, t, side="right", method="compare_all")
        rows = jnp.where(ok, k, self.lags)
        parts = []
        for fl, part in zip(self.fluxes, carry.collective, strict=True):
            a_t = jnp.where((n == 0)[..., None], part.a0, part.rec_a[jnp.maximum(n - 1, 0)])
            if scene.streaming:
                a_t = a_t * jnp.exp(fl.degree * omega0 * (t - carry.t0))[..., None]
            parts.append(_replace(part, o_a=part.o_a.at[jnp.arange(L)[:, None], rows].set(a_t, mode="drop")))
        o_k = o.k + jnp.sum(ok, axis=1, dtype=jnp.int32)
        pending = o.on & (o_k < self.lags) & (o.t + o_k * self.lag_time <= t_fold)
        origins = _replace(
            o, k=o_k, on=o.on & (o_k < self.lags), overflow=o.overflow + jnp.sum(pending, dtype=jnp.int32)
        )
        return _replace(carry, origins=origins, collective=tuple(parts))

    @staticmethod
    def contract(o_a, o_b, o_w, o_k, lags):
        """The contribution of finished origins: C[k, b, f] = sum_o w_o sum_comp A_o(k) B_o(b, f), the
        weights W[k] of the lags reached and SA[k] = sum_o w_o A_o(k). Leading axes of the inputs are origins."""
        reached = (jnp.arange(lags)[None, :] < o_k[:, None]) * o_w[:, None]  # (L, lags)
        wa = o_a * reached[..., None]
        # origin by origin and component by component, in a fixed order (``dynamics.dot_last``)
        term = lambda i: dynamics.dot_last(wa[i][:, None, None, :], o_b[i][None])  # noqa: E731
        c = lax.fori_loop(1, wa.shape[0], lambda i, acc: acc + term(i), term(0))
        return c, jnp.sum(reached, axis=0), jnp.sum(wa, axis=0)

    def on_fold(self, scene, carry, state, params):
        return self._fold(scene, carry, state, params, take=not self.renewed, sample=True)

    def renew(self, scene, carry, state, params):
        """A time origin at ``state``, whose velocities were just renewed (``jaxdsmc.origins``): the origins
        still open are closed first (their lags not reached are not counted; the pending ones are
        ``overflow``), so that no correlation spans the renewal."""
        o = carry.origins
        pending = o.on & (o.k < self.lags)
        carry = _replace(
            carry, origins=_replace(o, on=jnp.zeros_like(o.on), overflow=o.overflow + jnp.sum(pending, dtype=jnp.int32))
        )
        if self.self_every:
            carry = _replace(carry, own=_replace(carry.own, on=jnp.zeros_like(carry.own.on)))
        # the histogram sampled this instant already, at the fold before the renewal (same one-particle law)
        return self._fold(scene, carry, state, params, take=True, sample=False)

    def _binned(self, v, bins):
        """Per speed bin, in one scatter-add per particle (float32 within a bin, float64 from there on): every
        flux's origin features B_bf, the particle count and the equal-time self products S0_bhf. Also returns
        the per-particle features, which the self part reuses."""
        origin_v = [fl.origin(v) for fl in self.fluxes]
        own_v = [fl.own(v) for fl in self.fluxes]
        n = v.shape[0]
        # (the products written out, ``dynamics.dot_last``: the same rounding for any walkers per device)
        products = [dynamics.dot_last(g[:, :, None], b[:, None]) for g, b in zip(own_v, origin_v, strict=True)]
        stats = [b.reshape(n, -1) for b in origin_v] + [jnp.ones((n, 1), v.dtype)]
        stats += [p.reshape(n, -1) for p in products]
        per_bin = _pairs.segment_sum(jnp.concatenate(stats, axis=1), bins, self.bins).astype(F64)
        sizes = [s.shape[1] for s in stats]
        pieces = jnp.split(per_bin, [sum(sizes[: i + 1]) for i in range(len(sizes) - 1)], axis=1)
        nfl = len(self.fluxes)
        return origin_v, own_v, pieces[:nfl], pieces[nfl][:, 0], pieces[nfl + 1 :]

    def _fold_collective(self, flux, part, b, s0, v, o, slot, keep, w, put):
        """One flux at a fold: the origin leaving ``slot`` contracted into C, SA (``keep``: 1 if one leaves), the
        new origin's B and equal-time sums in, A recomputed from the state. Also returns the lag weights."""
        b = b.reshape(part.o_b.shape[1:])
        dc, dw, dsa = self.contract(
            part.o_a[slot][None], part.o_b[slot][None], o.w[slot][None], o.k[slot][None], self.lags
        )
        a = dynamics.particle_sum(flux.flux(v))
        new = Collective(
            a=a,
            a0=a,
            rec_a=part.rec_a,
            o_a=put(part.o_a, jnp.zeros_like(part.o_a[slot])),
            o_b=put(part.o_b, b),
            C=part.C + keep * dc,
            SA=part.SA + keep * dsa,
            SB=part.SB + w * b,
            S0=part.S0 + w * s0.reshape(part.S0.shape),
        )
        return new, dw

    def _fold(self, scene, carry, state, params, take: bool, sample: bool):
        """A fold: lag points, then a time origin at ``state`` if ``take``, and the state into the histogram
        if ``sample`` (``CorrelationCarry``)."""
        omega0 = jnp.asarray(params.omega0, F64)
        carry = self._lag_points(scene, carry, state.time, omega0)
        v = state.velocities
        bin_of = jnp.floor(jnp.sqrt(dynamics.squared_norm(v)) / carry.dv.astype(v.dtype)).astype(jnp.int32)
        bins = jnp.clip(bin_of, 0, self.bins - 1)
        # The origin sits at the fold instant, where the state is exact: placed at the middle of its remaining
        # half-step (the former rule) it read every lag d tau / 4 late, and J'(t) decayed faster than any
        # reversible dynamics allows at short times (J'(h)/J'(0) 0.5% below exp(-lambda_S h) for elastic spheres
        # at K = N/20; eta* 0.5-0.7% low)
        in_window = state.time >= carry.start
        inside = in_window & take
        hold = _holding_time(scene, state, omega0)
        w = jnp.where(inside, hold, 0.0)
        w_hist = jnp.where(in_window & sample, hold, 0.0)
        t_origin = state.time
        o = carry.origins
        # the origin leaving the ring (finished, or cut short: overflow) is contracted into the sums
        slot = o.count % self.origins
        leaving = inside & (o.w[slot] > 0)
        keep = jnp.where(leaving, 1.0, 0.0)
        put = lambda old, val: old.at[slot].set(jnp.where(inside, val, old[slot]))  # noqa: E731
        origin_v, own_v, b_bins, counts, s0_bins = self._binned(v, bins)
        parts, dw = [], None
        for fl, part, b, s0 in zip(self.fluxes, carry.collective, b_bins, s0_bins, strict=True):
            part, dw = self._fold_collective(fl, part, b, s0, v, o, slot, keep, w, put)
            parts.append(part)
        origins = Origins(
            t=put(o.t, t_origin),
            w=put(o.w, w),
            k=put(o.k, 0),
            on=put(o.on, True),
            count=o.count + inside,
            overflow=o.overflow + (leaving & o.on[slot]),
            W=o.W + keep * dw,
            SW=o.SW + w,
        )
        new = _replace(
            carry,
            t0=state.time,
            step=jnp.zeros((), jnp.int32),
            origins=origins,
            H=carry.H + w_hist * counts,
            HW=carry.HW + w_hist,
            F=carry.F + w_hist * jnp.sum(bin_of >= self.bins, dtype=F64),
            collective=tuple(parts),
        )
        if self.renewed:
            blocks = self._add_to_block(carry.blocks, carry.start, t_origin, w, parts, b_bins, s0_bins)
            new = _replace(new, blocks=blocks)
        if self.self_every:
            own, own_fluxes = self.self_part.fold(
                carry.own, carry.own_fluxes, state.time, t_origin, o.count, inside, w, bins, own_v, origin_v
            )
            new = _replace(new, own=own, own_fluxes=own_fluxes)
        return new

"""Green-Kubo correlations of the traceless momentum flux: J'(t) (Eq. 26 of the seed paper) and its self
part J1(t) (Eq. 29), with the modified flux Phi left open until the analysis.

The modified flux is Phi_ab(c) = -c_a d ln chi / d c_b = -Q_ab(c) psi(c), psi(c) = (ln chi)'(c)/c, with
Q the traceless quadratic form; every traceless component gives the same correlation (isotropy), so all
of them are averaged (2 in 2-D, 5 in 3-D). Since psi is only known once the velocity distribution has been
measured (Fig. 1), the observable records the correlations *per speed bin* of the time origin,

    C_b(t) = < sum_comp A_comp(t) B_comp,b(0) >,   A = sum_i Q(v_i),   B_b = sum_{i: |v_i| in bin b} Q(v_i),

so that J'(t) = -sum_b psi(c_b) C_b(t) / (N v0^2 n_comp) for any psi chosen afterwards. One run thus gives the
speed histogram (Fig. 1) and the correlations for the psi fitted to it.

Sampling is exact in real time: A is kept current in O(K) per step from the colliding pairs, each step's
collision instant and A are recorded, and at every fold the lag points t_o + k dt of all active time
origins that fell in the sweep read A from the records. Time origins are the folded states (O(N) work
there); each is weighted by its holding time and placed at its midpoint, so that the origins sample time
uniformly. An origin keeps its A(t_o + k dt) series in the ring and is contracted with its B once, when
its slot is reused (``contract``); the analysis contracts the origins still in the ring. The self part
needs per-particle memory and is measured at the folds of a few origins (every ``self_every``-th), in
lag bins. Memory is fixed (ring buffers), accumulators are float64.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp

from jaxdsmc import _pairs, _validate, dynamics

F64 = jnp.float64


def traceless_components(v: jax.Array) -> list[jax.Array]:
    """The orthonormal traceless quadratic forms Q(v) as a list of arrays (...): d = 2: v_x v_y,
    (v_x^2 - v_y^2)/2; d = 3: v_x v_y, v_x v_z, v_y v_z, (v_x^2 - v_y^2)/2, (v_x^2 + v_y^2 - 2 v_z^2)/(2 sqrt 3)."""
    x, y = v[..., 0], v[..., 1]
    if v.shape[-1] == 2:
        return [x * y, (x * x - y * y) / 2]
    z = v[..., 2]
    return [x * y, x * z, y * z, (x * x - y * y) / 2, (x * x + y * y - 2 * z * z) / (2 * math.sqrt(3))]


def traceless(v: jax.Array) -> jax.Array:
    """``traceless_components`` stacked on a last axis: (..., n_comp)."""
    return jnp.stack(traceless_components(v), axis=-1)


def components(dim: int) -> int:
    return 2 if dim == 2 else 5


@dataclass(frozen=True)
class ShearCorrelation:
    """Binned Green-Kubo correlations of the traceless momentum flux; see the module docstring.

    Parameters
    ----------
    lags, lag_time : lag grid t_k = k lag_time, k < lags (real time).
    bins, max_speed : speed bins over [0, max_speed * speed) (``speed`` from the run settings, the
        expected thermal speed); the last bin also holds faster particles, which are counted in ``F``.
    origins : ring of active time origins; must cover lags * lag_time of folds.
    per_fold : bound on the lag points of one origin that fall in one sweep.
    self_every, self_origins, self_lags, self_particles : J1(t) from every ``self_every``-th origin
        (0: only J1(0)), a ring of ``self_origins`` of them, in ``self_lags`` lag bins over the same window,
        followed on the first ``self_particles`` particles (labels are exchangeable; J1(0) uses all).
    """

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

    def __post_init__(self):
        for name, lo in (("lags", 2), ("bins", 4), ("origins", 1), ("per_fold", 1), ("self_every", 0)):
            _validate.integer(f"ShearCorrelation.{name}", getattr(self, name), lo, 10**7)
        for name in ("self_origins", "self_lags", "self_particles"):
            _validate.integer(f"ShearCorrelation.{name}", getattr(self, name), 1, 10**7)
        _validate.real("ShearCorrelation.lag_time", self.lag_time, 0.0, lo_open=True)
        _validate.real("ShearCorrelation.max_speed", self.max_speed, 0.0, lo_open=True)

    @property
    def window(self) -> float:
        return self.lags * self.lag_time

    def init(self, scene, state, settings):
        n, c, b = scene.particles, components(scene.dim), self.bins
        f, L = scene.steps_per_fold, self.origins
        zeros = lambda *shape: jnp.zeros(shape, F64)  # noqa: E731
        a = dynamics.particle_sum(traceless(state.velocities))
        carry = {
            "start": settings["start"],
            "dv": settings["speed"] * self.max_speed / b,
            "a": a,
            "a0": a,
            "t0": state.time,
            "step": jnp.zeros((), jnp.int32),
            "rec_t": zeros(f),
            "rec_a": zeros(f, c),
            # the ring of time origins: time, weight, binned B, A at the lag points reached so far
            "o_t": zeros(L),
            "o_w": zeros(L),
            "o_b": zeros(L, b, c),
            "o_a": zeros(L, self.lags, c),
            "o_k": jnp.zeros((L,), jnp.int32),
            "o_on": jnp.zeros((L,), bool),
            "count": jnp.zeros((), jnp.int32),
            "overflow": jnp.zeros((), jnp.int32),
            # accumulated over the finished (contracted) origins
            "C": zeros(self.lags, b),
            "W": zeros(self.lags),
            "SA": zeros(self.lags, c),
            "SB": zeros(b, c),
            "SW": zeros(),
            "H": zeros(b),
            "S0": zeros(b),
            "F": zeros(),  # particles faster than the last bin (counted in it), weighted like H
        }
        if self.self_every:
            m, ns = self.self_origins, min(n, self.self_particles)
            carry |= {
                "s_bin": jnp.zeros((m, ns), jnp.int32),
                "s_q": jnp.zeros((m, ns, c), scene.jnp_dtype),
                "s_t": zeros(m),
                "s_w": zeros(m),
                "s_on": jnp.zeros((m,), bool),
                "C1": zeros(self.self_lags, b),
                "W1": zeros(self.self_lags),
                "T1": zeros(self.self_lags),
            }
        return carry

    def step_rows_count(self, scene) -> int:
        return components(scene.dim)

    def step_rows(self, scene, before, after):
        """The change of A = sum_i Q(v_i) per candidate pair (zero where not accepted): (n_comp, K)."""
        qa, qb = traceless_components(after), traceless_components(before)
        return [a[0] + a[1] - b[0] - b[1] for a, b in zip(qa, qb, strict=True)]

    def on_step(self, scene, carry, before, after, info, params, pairs):
        a = carry["a"] + pairs.sums[scene.observables.index(self)]
        i = carry["step"]
        return {
            **carry,
            "a": a,
            "rec_t": carry["rec_t"].at[i].set(info.collision_time),
            "rec_a": carry["rec_a"].at[i].set(a),
            "step": i + 1,
        }

    def _lag_points(self, scene, carry, t_fold, omega0):
        """Record A at the lag points of the active origins that fell in the finished sweep."""
        L, P = self.origins, self.per_fold
        k = carry["o_k"][:, None] + jnp.arange(P, dtype=jnp.int32)[None, :]
        t = carry["o_t"][:, None] + k * self.lag_time
        ok = carry["o_on"][:, None] & (k < self.lags) & (t <= t_fold)
        n = jnp.searchsorted(carry["rec_t"], t, side="right")
        a_t = jnp.where((n == 0)[..., None], carry["a0"], carry["rec_a"][jnp.maximum(n - 1, 0)])
        if scene.streaming:
            a_t = a_t * jnp.exp(2 * omega0 * (t - carry["t0"]))[..., None]
        rows = jnp.where(ok, k, self.lags)
        o_a = carry["o_a"].at[jnp.arange(L)[:, None], rows].set(a_t, mode="drop")
        o_k = carry["o_k"] + jnp.sum(ok, axis=1, dtype=jnp.int32)
        pending = carry["o_on"] & (o_k < self.lags) & (carry["o_t"] + o_k * self.lag_time <= t_fold)
        return {
            **carry,
            "o_a": o_a,
            "o_k": o_k,
            "o_on": carry["o_on"] & (o_k < self.lags),
            "overflow": carry["overflow"] + jnp.sum(pending, dtype=jnp.int32),
        }

    @staticmethod
    def contract(o_a, o_b, o_w, o_k, lags):
        """The contribution of finished origins: C[k, b] = sum_o w_o sum_comp A_o(k) B_o(b), the weights
        W[k] of the lags reached and SA[k] = sum_o w_o A_o(k). Leading axes of the inputs are origins."""
        reached = (jnp.arange(lags)[None, :] < o_k[:, None]) * o_w[:, None]  # (L, lags)
        wa = o_a * reached[..., None]
        c = sum(wa[:, :, None, i] * o_b[:, None, :, i] for i in range(o_a.shape[-1]))  # (L, lags, bins)
        return jnp.sum(c, axis=0), jnp.sum(reached, axis=0), jnp.sum(wa, axis=0)

    def _self_part(self, scene, carry, state, q, inside, weight, t_origin, bins):
        m, nb = self.self_origins, self.bins
        width = self.window / self.self_lags
        lag = state.time - carry["s_t"]
        lbin = jnp.floor(lag / width).astype(jnp.int32)
        ok = carry["s_on"] & (lbin < self.self_lags)
        ns = carry["s_bin"].shape[1]
        x = sum(q[None, :ns, i] * carry["s_q"][..., i] for i in range(q.shape[-1]))  # (m, ns), float32
        flat = (jnp.arange(m, dtype=jnp.int32)[:, None] * nb + carry["s_bin"]).reshape(-1)
        per_bin = _pairs.segment_sum(x.reshape(-1), flat, m * nb).reshape(m, nb).astype(F64)
        w = jnp.where(ok, carry["s_w"], 0.0)
        rows = jnp.where(ok, lbin, self.self_lags)
        carry = {
            **carry,
            "C1": carry["C1"].at[rows].add(per_bin * w[:, None], mode="drop"),
            "W1": carry["W1"].at[rows].add(w, mode="drop"),
            "T1": carry["T1"].at[rows].add(w * lag, mode="drop"),
            "s_on": ok,
        }
        # a new self origin every self_every-th origin
        new = inside & (carry["count"] % self.self_every == 0)
        slot = (carry["count"] // self.self_every) % m
        put = lambda key, val: carry[key].at[slot].set(jnp.where(new, val, carry[key][slot]))  # noqa: E731
        return {
            **carry,
            "s_bin": put("s_bin", bins[:ns]),
            "s_q": put("s_q", q[:ns]),
            "s_t": put("s_t", t_origin),
            "s_w": put("s_w", weight),
            "s_on": put("s_on", True),
        }

    def on_fold(self, scene, carry, state, params):
        omega0 = jnp.asarray(params.omega0, F64)
        carry = self._lag_points(scene, carry, state.time, omega0)
        v = state.velocities
        q = traceless(v)
        a = dynamics.particle_sum(q)
        speed = jnp.sqrt(dynamics.squared_norm(v))
        bin_of = jnp.floor(speed / carry["dv"].astype(v.dtype)).astype(jnp.int32)
        bins = jnp.clip(bin_of, 0, self.bins - 1)
        # holding time of the folded state: until the collisions of the next step, at half its d tau,
        # with the number of processed candidates at the run's average (it does not depend on the velocities)
        k_eff = state.candidates.astype(F64) / jnp.maximum(state.steps, 1)
        dtau = 2 * k_eff / (scene.particles * scene.beta * 2 * jnp.sqrt(state.vmax2.astype(F64)))
        hold = dynamics.elapsed(scene, dtau / 2, omega0)
        inside = state.time >= carry["start"]
        w = jnp.where(inside, hold, 0.0)
        t_origin = state.time + hold / 2
        # the origin leaving the ring (finished, or cut short: overflow) is contracted into the sums
        slot = carry["count"] % self.origins
        leaving = inside & (carry["o_w"][slot] > 0)
        dc, dw, dsa = self.contract(
            carry["o_a"][slot][None],
            carry["o_b"][slot][None],
            carry["o_w"][slot][None],
            carry["o_k"][slot][None],
            self.lags,
        )
        keep = jnp.where(leaving, 1.0, 0.0)
        # one scatter-add of (Q, 1, |Q|^2) per particle; float32 within a bin, float64 from there on
        stats = jnp.concatenate([q, jnp.ones_like(speed)[:, None], dynamics.squared_norm(q)[:, None]], axis=1)
        per_bin = _pairs.segment_sum(stats, bins, self.bins).astype(F64)
        b, counts, q2 = per_bin[:, :-2], per_bin[:, -2], per_bin[:, -1]
        put = lambda key, val: carry[key].at[slot].set(jnp.where(inside, val, carry[key][slot]))  # noqa: E731
        new = {
            **carry,
            "a": a,
            "a0": a,
            "t0": state.time,
            "step": jnp.zeros((), jnp.int32),
            "C": carry["C"] + keep * dc,
            "W": carry["W"] + keep * dw,
            "SA": carry["SA"] + keep * dsa,
            "o_t": put("o_t", t_origin),
            "o_w": put("o_w", w),
            "o_b": put("o_b", b),
            "o_a": put("o_a", jnp.zeros_like(carry["o_a"][slot])),
            "o_k": put("o_k", 0),
            "o_on": put("o_on", True),
            "overflow": carry["overflow"] + (leaving & carry["o_on"][slot]),
            "SB": carry["SB"] + w * b,
            "SW": carry["SW"] + w,
            "H": carry["H"] + w * counts,
            "S0": carry["S0"] + w * q2,
            "F": carry["F"] + w * jnp.sum(bin_of >= self.bins, dtype=F64),
        }
        if self.self_every:
            new = self._self_part(scene, new, state, q, inside, w, t_origin, bins)
        return {**new, "count": carry["count"] + inside}

"""Where a sweep's time goes: the draws, the candidate selection, the fold, and the rest (the gather, the
collision physics and the scatter), timed side by side under the same vmap after compilation.

Steady representation at alpha = 0.6 (d = 2), N = 10^4, 16 replicas, float32, default slots per step; one fold
is ``steps_per_fold`` steps. Each piece is a jitted function of the same walkers, timed over 20 calls.

    python benchmarks/step_cost.py        # about a minute on 2 cores
"""

from __future__ import annotations

import dataclasses
import time

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from jaxdsmc import dynamics  # noqa: E402

# isort: on

N, R, ALPHA = 10_000, 16, 0.6


def main() -> int:
    scene = jd.Scene(dim=2, particles=N, replicas=R, dtype="float32", streaming=True)
    params = jd.Params(alpha=ALPHA, omega0=float(jd.theory.zeta0(ALPHA, 2)) / 2)
    keys = jax.random.split(jax.random.key(0), R)
    state = jax.vmap(lambda k: dynamics.init(scene, k))(keys)
    steps = jnp.arange(scene.steps_per_fold, dtype=jnp.uint32)

    def draws(key):
        return jax.vmap(lambda j: dynamics.draw(scene, key, j))(steps)

    def draw_only(key, st):
        d = draws(key)
        return jnp.sum(d.uniforms) + jnp.sum(d.fresh)

    def draw_select(key, st):
        def body(s, xs):
            cand, arrival, chosen, owner = dynamics.select(scene, s, xs)
            s = dataclasses.replace(s, owner=owner, queue=cand, arrival=arrival, deferred=~chosen, steps=s.steps + 1)
            return s, jnp.sum(chosen)

        return jnp.sum(jax.lax.scan(body, st, draws(key))[1])

    pieces = {
        "sweep": lambda k, s: dynamics.sweep(scene, k, s, params)[0].energy,
        "draws": draw_only,
        "draws + selection": draw_select,
        "fold": lambda k, s: dynamics.fold(scene, s, params).energy,
    }
    times = {}
    for name, fn in pieces.items():
        f = jax.jit(jax.vmap(fn))
        jax.block_until_ready(f(keys, state))
        start = time.perf_counter()
        for i in range(20):
            out = f(jax.random.split(jax.random.key(i + 1), R), state)
        jax.block_until_ready(out)
        times[name] = (time.perf_counter() - start) / 20
        print(f"{name:20s} {1e3 * times[name]:6.2f} ms per fold")
    rest = times["sweep"] - times["draws + selection"] - times["fold"]
    print(f"{'gather, physics, scatter':20s} {1e3 * rest:6.2f} ms per fold (the sweep minus the others)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

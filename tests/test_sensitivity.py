"""Derivatives through the engine: forward and reverse mode agree; the estimators of jaxdsmc.sensitivity."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxdsmc as jd
from jaxdsmc import dynamics, restitution


@pytest.mark.parametrize("law", ["constant", "exponential"])
def test_forward_and_reverse_mode_agree_on_a_short_horizon(law):
    """jax.jacfwd (jvp) and jax.jacrev (vjp, sweeps rematerialised with jax.checkpoint) of the final
    temperature, the time reached and the log-probability of the decisions, float64, to 1e-8."""
    streaming = law == "constant"
    scene = jd.Scene(particles=64, streaming=streaming, score=True, dtype="float64", restitution=restitution.law(law))
    state0 = jd.init(scene, jax.random.key(0))

    def f(theta):
        params = jd.Params(alpha=theta[0], omega0=theta[1] if streaming else 0.0, g_c=theta[2])
        sweep = jax.checkpoint(
            lambda st, k: (jd.sweep(scene, jax.random.fold_in(jax.random.key(1), k), st, params)[0], None)
        )
        st, _ = jax.lax.scan(sweep, state0, jnp.arange(3))
        return jnp.stack([dynamics.temperature(scene, st, params.omega0), st.log_prob, st.time])

    theta = jnp.array([0.6, 0.3, 0.8])
    fwd, rev = jax.jacfwd(f)(theta), jax.jacrev(f)(theta)
    assert np.all(np.isfinite(fwd)) and np.abs(fwd[:2, 0]).min() > 1e-3  # alpha moves T and the score
    if law == "exponential":
        assert np.abs(fwd[:2, 2]).min() > 1e-4  # and so does g_c
    # the score does not depend on omega0 (scale-invariant decisions): exactly 0 up to round-off
    np.testing.assert_allclose(rev, fwd, rtol=1e-8, atol=1e-12 * np.abs(fwd).max())

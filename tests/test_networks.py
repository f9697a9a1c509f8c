"""The networks' orthogonal initialisation, and the jaxlib bug it works around."""

import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from discodance.agents.networks import QR_DEADLOCKS_ON_JAXLIB, orthogonal

# eight vmapped orthogonal inits of 40 seeds in one program: what every run of many seeds does
# on every core (a test worker is pinned to one; the deadlock needs two threads)
REPRODUCER = ("import os\nos.sched_setaffinity(0, range(os.cpu_count()))\nimport jax\n{init}\n"
              "init = lambda k: [orthogonal(kk, (64 + i, 64)) for i, kk in enumerate(jax.random.split(k, 8))]\n"
              "jax.block_until_ready(jax.jit(jax.vmap(init))(jax.random.split(jax.random.PRNGKey(0), 40)))\n")


@pytest.mark.parametrize("shape", [(256, 256), (258, 32), (3, 40), (1, 5)])
def test_orthogonal_init_is_jax_orthogonal_init(shape):
    """The same draw as ``jax.nn.initializers.orthogonal()``: Q with R's diagonal positive."""
    key = jax.random.PRNGKey(shape[0] * 1000 + shape[1])
    ours = np.asarray(orthogonal(key, shape))
    np.testing.assert_allclose(ours, jax.nn.initializers.orthogonal()(key, shape, jnp.float32), atol=1e-5)
    gram = ours.T @ ours if shape[0] >= shape[1] else ours @ ours.T
    np.testing.assert_allclose(gram, np.eye(min(shape)), atol=1e-5)


def test_initialising_many_seeds_of_many_networks_finishes():
    """jaxlib 0.10's LAPACK QR deadlocked here on a multi-core CPU: eight vmapped network
    inits of 40 seeds in one program never returned. Run on every core, in a process of its own."""
    script = REPRODUCER.format(init="from discodance.agents.networks import orthogonal")
    subprocess.run([sys.executable, "-c", script], check=True, timeout=120)


def test_jax_own_initializer_comes_back_once_jaxlib_fixes_its_qr():
    """Says when the host QR can go: on a jaxlib not known to deadlock, jax's own orthogonal
    initializer runs the reproducer; once it finishes, use it again (networks.orthogonal)."""
    import jaxlib

    if jaxlib.__version__ in QR_DEADLOCKS_ON_JAXLIB:
        pytest.skip(f"jaxlib {jaxlib.__version__} deadlocks in its QR (networks.QR_DEADLOCKS_ON_JAXLIB)")
    script = REPRODUCER.format(init="orthogonal = lambda k, s: jax.nn.initializers.orthogonal()(k, s)")
    try:
        subprocess.run([sys.executable, "-c", script], check=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail(f"jaxlib {jaxlib.__version__} deadlocks too: add it to networks.QR_DEADLOCKS_ON_JAXLIB")
    pytest.fail(f"jaxlib {jaxlib.__version__}'s QR no longer deadlocks: networks.orthogonal can use "
                f"jax.nn.initializers.orthogonal() again, and QR_DEADLOCKS_ON_JAXLIB can go")

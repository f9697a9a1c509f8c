"""The networks: skill-conditioned actor and twin critic, and the skill discriminator.

Parameters are plain dicts of arrays (pytrees), initialised orthogonally with zero biases.
Architecture as in the DISCO-DANCE release (docs/algorithms/sac.md):

* actor:  [s, z] -> Linear -> LayerNorm -> tanh -> Linear -> ReLU -> Linear -> (mu, log_std)
* critic: [s, a, z] -> Linear -> LayerNorm -> tanh, then two heads Linear -> ReLU -> Linear
* discriminator: s -> Linear -> ReLU -> Linear -> ReLU -> Linear -> one logit per skill slot

A discrete skill enters the first layer as a one-hot vector. Multiplying a one-hot by a
weight matrix selects one row, so each first layer keeps a separate ``skill`` matrix
(capacity x hidden) and looks the row up: the same function as the one-hot matmul without
its FLOPs. Growing the skill set copies rows of these matrices.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


# jaxlib 0.10.0, 0.10.1 and 0.10.2 deadlock a multi-core CPU when several vmapped LAPACK QRs run
# in one program (every network of many seeds initialised at once): the QR kernel waits on
# XLA's intra-op thread pool from a thread of that pool. 0.8.3 and 0.9.2 do not.
# tests/test_networks.py says when a newer jaxlib lets jax's own initializer back in.
QR_DEADLOCKS_ON_JAXLIB = ("0.10.0", "0.10.1", "0.10.2")


def _host_q(a: np.ndarray) -> np.ndarray:
    """The Q of a = QR for a stack of tall matrices (..., m, n), scaled so that R's diagonal
    is positive, by NumPy's LAPACK (outside XLA's thread pool)."""
    q, r = np.linalg.qr(np.asarray(a))
    signs = np.sign(np.diagonal(r, axis1=-2, axis2=-1))
    return (q * np.where(signs == 0, 1, signs)[..., None, :]).astype(a.dtype)


def orthogonal(key, shape: tuple[int, int], dtype=jnp.float32):
    """A random (semi-)orthogonal matrix, the same as ``jax.nn.initializers.orthogonal()``
    (the same normal draws, the same Q up to rounding), its QR computed on the host: jaxlib's
    deadlocks (QR_DEADLOCKS_ON_JAXLIB), and a QR in plain JAX ops takes seconds to compile."""
    n_rows, n_cols = shape
    tall = n_rows >= n_cols
    a = jax.random.normal(key, (n_rows, n_cols) if tall else (n_cols, n_rows), dtype)
    q = jax.pure_callback(_host_q, jax.ShapeDtypeStruct(a.shape, dtype), a, vmap_method="broadcast_all")
    return q if tall else q.T


def linear_init(key, n_in: int, n_out: int) -> dict:
    return {"w": orthogonal(key, (n_in, n_out)), "b": jnp.zeros((n_out,), jnp.float32)}


def linear(p: dict, x):
    return x @ p["w"] + p["b"]


def layer_norm(p: dict, x, eps: float = 1e-5):
    mean = x.mean(-1, keepdims=True)
    var = jnp.square(x - mean).mean(-1, keepdims=True)
    return (x - mean) * jax.lax.rsqrt(var + eps) * p["scale"] + p["bias"]


def _trunk_init(key, n_in: int, capacity: int, hidden: int) -> dict:
    """First layer of actor and critic: input weights, per-skill rows, LayerNorm."""
    # orthogonal init of the full [input; one-hot] matrix, split into its two row blocks
    full = orthogonal(key, (n_in + capacity, hidden))
    return {"w": full[:n_in], "skill": full[n_in:], "b": jnp.zeros((hidden,), jnp.float32),
            "ln": {"scale": jnp.ones((hidden,), jnp.float32), "bias": jnp.zeros((hidden,), jnp.float32)}}


def _trunk(p: dict, x, skill):
    """tanh(LayerNorm(x W + z W_skill + b)). A discrete skill (an integer) stands for a
    one-hot z, whose product is a row lookup; a continuous skill is a vector z."""
    skill_term = p["skill"][skill] if jnp.issubdtype(skill.dtype, jnp.integer) else skill @ p["skill"]
    h = x @ p["w"] + skill_term + p["b"]
    return jnp.tanh(layer_norm(p["ln"], h))


def actor_init(key, obs_dim: int, action_dim: int, capacity: int, hidden: int) -> dict:
    k1, k2, k3 = jax.random.split(key, 3)
    return {"trunk": _trunk_init(k1, obs_dim, capacity, hidden),
            "hidden": linear_init(k2, hidden, hidden),
            "out": linear_init(k3, hidden, 2 * action_dim)}


def actor_apply(p: dict, obs, skill):
    """Pre-tanh Gaussian of the policy pi(a|s, z): (mu, log_std), log_std in [-5, 2]."""
    h = jax.nn.relu(linear(p["hidden"], _trunk(p["trunk"], obs, skill)))
    mu, raw = jnp.split(linear(p["out"], h), 2, axis=-1)
    log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (jnp.tanh(raw) + 1.0)
    return mu, log_std


def critic_init(key, obs_dim: int, action_dim: int, capacity: int, hidden: int,
                successor_features: int = 0) -> dict:
    """Twin critic. With ``successor_features = d`` each head outputs psi(s, a, w) in R^d and
    Q = psi^T w (APS), for continuous skills w in R^d."""
    k1, k2, k3, k4, k5 = jax.random.split(key, 5)
    out_dim = successor_features or 1
    heads = [(linear_init(ka, hidden, hidden), linear_init(kb, hidden, out_dim)) for ka, kb in ((k2, k3), (k4, k5))]
    out_w = jnp.stack([h[1]["w"] for h in heads])  # (2, hidden, d)
    out_b = jnp.stack([h[1]["b"] for h in heads])  # (2, d)
    # both heads' hidden layers side by side: one (hidden, 2 hidden) matmul instead of two
    return {"trunk": _trunk_init(k1, obs_dim + action_dim, capacity, hidden),
            "hidden": {"w": jnp.concatenate([h[0]["w"] for h in heads], 1),
                       "b": jnp.concatenate([h[0]["b"] for h in heads])},
            "out": {"w": out_w if successor_features else out_w[..., 0], "b": out_b if successor_features else out_b[:, 0]}}


def critic_apply(p: dict, obs, action, skill):
    """The twin soft Q-values Q1(s, a, z), Q2(s, a, z), shape (..., 2)."""
    h = _trunk(p["trunk"], jnp.concatenate([obs, action], -1), skill)
    g = jax.nn.relu(linear(p["hidden"], h))
    g = g.reshape(g.shape[:-1] + (2, -1))
    if p["out"]["w"].ndim == 3:  # successor features: Q = psi^T w
        psi = jnp.einsum("...kh,khd->...kd", g, p["out"]["w"]) + p["out"]["b"]
        return (psi * skill[..., None, :]).sum(-1)
    return (g * p["out"]["w"]).sum(-1) + p["out"]["b"]


def discriminator_init(key, in_dim: int, capacity: int, hidden: int) -> dict:
    k1, k2, k3 = jax.random.split(key, 3)
    return {"l1": linear_init(k1, in_dim, hidden), "l2": linear_init(k2, hidden, hidden),
            "out": linear_init(k3, hidden, capacity)}


def discriminator_logits(p: dict, x, active):
    """Logits of q(z|s) over the skill slots; slots not in use get -inf."""
    h = jax.nn.relu(linear(p["l1"], x))
    h = jax.nn.relu(linear(p["l2"], h))
    return jnp.where(active, linear(p["out"], h), -jnp.inf)


# --- generic MLPs for the skill objectives ------------------------------------------------

def mlp_init(key, sizes: list[int]) -> list[dict]:
    keys = jax.random.split(key, len(sizes) - 1)
    return [linear_init(k, a, b) for k, a, b in zip(keys, sizes[:-1], sizes[1:])]


def mlp_apply(layers: list[dict], x):
    """ReLU between layers, none after the last."""
    for layer in layers[:-1]:
        x = jax.nn.relu(linear(layer, x))
    return linear(layers[-1], x)


def spectral_init(key, sizes: list[int]) -> dict:
    """An MLP with spectral normalisation on every layer: weights and power-iteration vectors."""
    layers = mlp_init(key, sizes)
    vectors = [jnp.ones((layer["w"].shape[1],), jnp.float32) / jnp.sqrt(layer["w"].shape[1]) for layer in layers]
    return {"layers": layers, "u": vectors}


def spectral_apply(params: dict, x):
    """The 1-Lipschitz MLP: each weight divided by its largest singular value, estimated by
    one power-iteration step from the stored vector (Miyato et al., 2018). Returns the output
    and the updated vectors. ReLU is 1-Lipschitz, so the whole map is."""
    new_u = []
    for i, (layer, u) in enumerate(zip(params["layers"], params["u"])):
        w = layer["w"]
        v = w @ u
        v = jax.lax.stop_gradient(v / (jnp.linalg.norm(v) + 1e-12))
        u = w.T @ v
        u = jax.lax.stop_gradient(u / (jnp.linalg.norm(u) + 1e-12))
        sigma = v @ w @ u
        x = x @ (w / sigma) + layer["b"]
        if i < len(params["layers"]) - 1:
            x = jax.nn.relu(x)
        new_u.append(u)
    return x, new_u


def vae_init(key, in_dim: int, hidden: int, code_dim: int) -> dict:
    k1, k2, k3, k4 = jax.random.split(key, 4)
    return {"enc": mlp_init(k1, [in_dim, hidden, hidden]), "mu": linear_init(k2, hidden, code_dim),
            "logvar": linear_init(k3, hidden, code_dim), "dec": mlp_init(k4, [code_dim, hidden, hidden, in_dim])}


def vae_losses(p: dict, x, key, beta: float):
    """A Gaussian VAE on x (B, d): (training loss, per-sample summed squared reconstruction
    error). The loss is beta * KL(q(code|x) || N(0, I)) + mean squared error, as URLB's SMM."""
    h = jax.nn.relu(mlp_apply(p["enc"], x))
    mu, logvar = linear(p["mu"], h), linear(p["logvar"], h)
    code = mu + jnp.exp(0.5 * logvar) * jax.random.normal(key, mu.shape)
    error = jnp.square(mlp_apply(p["dec"], code) - x)
    kl = -0.5 * (1 + logvar - jnp.square(mu) - jnp.exp(logvar)).sum(-1).mean()
    return beta * kl + error.mean(), error.sum(-1)

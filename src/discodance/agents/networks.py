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

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0

_orthogonal = jax.nn.initializers.orthogonal()


def linear_init(key, n_in: int, n_out: int) -> dict:
    return {"w": _orthogonal(key, (n_in, n_out), jnp.float32), "b": jnp.zeros((n_out,), jnp.float32)}


def linear(p: dict, x):
    return x @ p["w"] + p["b"]


def layer_norm(p: dict, x, eps: float = 1e-5):
    mean = x.mean(-1, keepdims=True)
    var = jnp.square(x - mean).mean(-1, keepdims=True)
    return (x - mean) * jax.lax.rsqrt(var + eps) * p["scale"] + p["bias"]


def _trunk_init(key, n_in: int, capacity: int, hidden: int) -> dict:
    """First layer of actor and critic: input weights, per-skill rows, LayerNorm."""
    # orthogonal init of the full [input; one-hot] matrix, split into its two row blocks
    full = _orthogonal(key, (n_in + capacity, hidden), jnp.float32)
    return {"w": full[:n_in], "skill": full[n_in:], "b": jnp.zeros((hidden,), jnp.float32),
            "ln": {"scale": jnp.ones((hidden,), jnp.float32), "bias": jnp.zeros((hidden,), jnp.float32)}}


def _trunk(p: dict, x, skill):
    """tanh(LayerNorm(x W + onehot(skill) W_skill + b)), the one-hot product as a row lookup."""
    h = x @ p["w"] + p["skill"][skill] + p["b"]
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


def critic_init(key, obs_dim: int, action_dim: int, capacity: int, hidden: int) -> dict:
    k1, k2, k3, k4, k5 = jax.random.split(key, 5)
    heads = [(linear_init(ka, hidden, hidden), linear_init(kb, hidden, 1)) for ka, kb in ((k2, k3), (k4, k5))]
    # both heads' hidden layers side by side: one (hidden, 2 hidden) matmul instead of two
    return {"trunk": _trunk_init(k1, obs_dim + action_dim, capacity, hidden),
            "hidden": {"w": jnp.concatenate([h[0]["w"] for h in heads], 1),
                       "b": jnp.concatenate([h[0]["b"] for h in heads])},
            "out": {"w": jnp.stack([h[1]["w"][:, 0] for h in heads]),  # (2, hidden)
                    "b": jnp.concatenate([h[1]["b"] for h in heads])}}


def critic_apply(p: dict, obs, action, skill):
    """The twin soft Q-values Q1(s, a, z), Q2(s, a, z), shape (..., 2)."""
    h = _trunk(p["trunk"], jnp.concatenate([obs, action], -1), skill)
    g = jax.nn.relu(linear(p["hidden"], h))
    g = g.reshape(g.shape[:-1] + (2, -1))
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

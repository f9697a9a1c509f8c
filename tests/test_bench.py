"""The benchmark's own measurements that need no training program."""

import time

import numpy as np
import pytest

from discodance.bench import matmul_gflops, simulator_steps_per_s


class _Sleeper:
    """A host simulator whose every step call takes 2 ms, whatever its batch."""

    action_range, action_dim = 1.0, 2

    def reset(self, seeds):
        return np.zeros((len(seeds), 3))

    def step(self, states, actions, seeds):
        time.sleep(0.002)
        return states

    def observe(self, states):
        return states


class _Env:
    pure_jax, sim = False, _Sleeper()


def test_simulator_rate_counts_every_environment_of_the_batch():
    one, four = simulator_steps_per_s(_Env(), 1, steps=50), simulator_steps_per_s(_Env(), 4, steps=50)
    assert one == pytest.approx(500, rel=0.3)   # 1 env step per 2 ms call
    assert four == pytest.approx(4 * one, rel=0.3)  # 4 per call


def test_matmul_rate_is_positive():
    assert matmul_gflops(n=64, seconds=0.05) > 0

import pytest

# A configuration small enough to compile and train in seconds on a CPU.
TINY = {"hidden_dim": 32, "batch_size": 32, "replay_size": 5000, "check_every": 500, "seed_steps": 200,
        "skills": 4, "max_skills": 12, "growth_threshold": 2, "eval_episodes": 2, "walk_repeats": 2,
        "eval_every": 2000, "checkpoint_every": 2000, "steps": 6000}


@pytest.fixture
def tiny():
    return dict(TINY)

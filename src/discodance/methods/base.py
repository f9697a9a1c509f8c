"""What a method is: the pieces it brings to the shared SAC core and the skill set.

A method module (one per method, ``methods/<name>.py``) defines a ``Method`` subclass and an
instance of it, ``METHOD``, which the registry (``methods/__init__.py``) names. The subclass
says which skill objective the method trains, its own settings (a dataclass nested in the run
config under the method's name: ``--set disdain.members=10``), the paper's preset values, the
rules its settings must satisfy, how its figures are annotated and, where the method has
them (UPSIDE's tree), its own loop pieces and state.
"""

from __future__ import annotations

import dataclasses

from discodance.core.errors import ConfigError
from discodance.envs.families import GROUPS, MAZE_GROUPS
from discodance.methods.guidance import Guidance, wanted


def require(ok: bool, message: str) -> None:
    if not ok:
        raise ConfigError(message)


def require_positive_ints(settings, prefix: str, zero_allowed: tuple[str, ...] = ()) -> None:
    """Every int field of a settings dataclass is at least 1 (those in ``zero_allowed``: 0)."""
    for field in dataclasses.fields(settings):
        value = getattr(settings, field.name)
        least = 0 if field.name in zero_allowed else 1
        if field.type in ("int", int) and value < least:  # (a type or its name, as annotations give it)
            raise ConfigError(f"{prefix}.{field.name} must be at least {least}, got {value}")


class Method:
    name = ""
    title = ""  # its name in tables (the paper's, e.g. "METRA"); empty: its command-line name
    summary = ("", "", "", "")  # its skills, its r_skill, its r_explore, its skill set
    objective_type = None   # its skill objective's class: ``discrete``, ``tracks_accuracy``
    Settings = None         # its own settings dataclass, or None
    replay_columns: tuple[str, ...] = ()  # per-transition columns its objective reads (Batch.extra)
    zero_allowed: tuple[str, ...] = ()    # its own int settings for which 0 is a value (else at least 1)
    one_policy_per_skill = True           # a skill is the shared policy at its slot (UPSIDE's runs its ancestors first)
    protocol_settings: tuple[str, ...] = ()  # its own settings that say how it is evaluated, not what it learns

    @property
    def discrete(self) -> bool:
        return self.objective_type.discrete

    def preset(self, level: str) -> dict:
        """The paper's settings for this method on an environment of ``level`` (the run config's
        fields; its own settings under its name)."""
        return fixed_skill_set(level)

    def validate(self, cfg) -> None:
        """Refuse settings this method cannot train with, naming the way out."""
        if self.Settings is not None:
            require_positive_ints(cfg.own, self.name, self.zero_allowed)
        if not self.discrete:
            require(not (cfg.guide.reward or cfg.guide.grow), f"{self.name} has continuous skills: guidance and growth need "
                                                 f"discrete skills (set guide.reward=false guide.grow=false)")
        elif not self.objective_type.tracks_accuracy:
            require(not (cfg.guide.reward or cfg.guide.grow),
                    f"{self.name} has no skill accuracy q(z|s), which guidance and growth need to find "
                    f"unconverged skills: use {self.name}-disco (with a discriminator beside it), or set "
                    f"guide.reward=false guide.grow=false")

    def objective(self, cfg, feature_dim: int, capacity: int, features):
        """The skill objective, on ``features(obs)`` of dimension ``feature_dim``."""
        raise NotImplementedError

    def guidance(self, pieces):
        """The skill set's growth and guidance (``methods/guidance.py``) where the config asks for
        them (``guide.reward``, ``guide.grow``); None: a fixed skill set, or a method whose own loop grows."""
        return Guidance(pieces) if wanted(pieces.cfg) else None

    def make_loop(self, pieces):
        """The method's own episodes, growth and evaluation (``training/engine.py: SkillSetLoop``'s
        hooks); None: the skill set's loop."""
        return None

    def make_task_loop(self, pieces):
        """The method's own finetuning loop (``training/engine.py: TaskLoop``'s hooks); None: the
        task loop of one skill of one policy."""
        return None

    def finetune_start(self, state, pretrained):
        """The finetuning state (seed axis first) given what it needs of the pretrained state
        beyond the networks ``training/finetune.py`` transplants (UPSIDE: its tree)."""
        return state

    def finetune_skill(self, state, chosen):
        """The finetuning state once skill ``chosen`` (seeds,) is selected (UPSIDE: the
        chosen leaf's own frozen policy becomes the trained actor)."""
        return state

    def eval_horizon(self, cfg) -> str:
        """How far its evaluation rollouts go: 'episode', the environment's episode length from a
        fresh reset (the one protocol, docs/coverage.md); UPSIDE may say 'execution'."""
        return "episode"

    def figure_hints(self, cfg, pieces=None) -> tuple[str, dict]:
        """What the skills figure's title adds, and keyword arguments for drawing each skill."""
        return ("(guide skill in bold red)" if cfg.guide.reward else ""), {}


def fixed_skill_set(level: str) -> dict:
    """A fixed set of skills, sampled uniformly (the paper's baselines)."""
    n = GROUPS[level].fixed_skills
    return {"skills": n, "max_skills": n, "guide.reward": False, "guide.grow": False, "priority": "uniform"}


# The growth rule (skills/skillset.py: GrowthRule) as the paper's text reads it, and as the authors'
# release has it (docs/presets.md, "The growth rule"). The release's, from its 10 initial skills,
# is the one that reproduces the paper's Table 1(a) on W and S (results/growth-rule-2M/): the default.
PAPER_RULE = {"guide.growth_compare": "<", "guide.convergence_test": "mean", "guide.growth_count": "live",
              "guide.stall_steps": 0}
RELEASE_RULE = {"guide.growth_compare": "<=", "guide.convergence_test": "any", "guide.growth_count": "frozen",
                "guide.stall_steps": 250_000}


def guided_skill_set(level: str) -> dict:
    """DISCO-DANCE's skill set: guided, sampled by error, growing to at most 100 by the release's
    growth rule; from the release's 10 skills on the 2D mazes and DMC (there with the guide
    found by the efficient random walk, App. B, D.3), from the paper's 30 on the Ant mazes and
    any Gymnasium environment."""
    own = {"skills": 10} if level in MAZE_GROUPS else {"skills": 10, "guide.efficient_walk": True} if level == "dmc" else {}
    return {"skills": 30, "max_skills": 100, "guide.reward": True, "guide.grow": True, "priority": "proportional",
            **RELEASE_RULE, **own}

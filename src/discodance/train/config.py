"""The configuration of a run: every setting, with its meaning, its default and its checks.

A run's configuration is built in three layers (see ``discodance.presets``):
the defaults below, the paper's preset for the (method, environment) pair, then the
user's ``--set key=value`` overrides. The resolved result is saved as ``config.json``
in the run directory.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
from dataclasses import dataclass

from discodance.errors import ConfigError

from discodance.methods import CONTINUOUS, METHODS


@dataclass
class Config:
    # --- the run -------------------------------------------------------------------------
    env: str = "maze/bottleneck"
    """Environment name, e.g. maze/bottleneck or maze/path/to/map.txt."""
    method: str = "disco-dance"
    """Skill-discovery method: disco-dance, diayn, disdain, smm, aps, lsd, lsd-disco or upside."""
    variant: str = ""
    """The named preset applied on top of the method's (docs/presets.md), e.g. no-random-walk."""
    seeds: int = 1
    """Independent seeds, trained together as a vmap axis in one process."""
    seed: int = 0
    """The first seed; the run trains seeds seed .. seed + seeds - 1."""
    steps: int = 5_000_000
    """Environment-step budget per seed; guide-search and random-walk steps count too."""

    # --- environment ---------------------------------------------------------------------
    episode_length: int = 0
    """Skill trajectory length T; 0 takes the environment's (30 for the 5x5 mazes, 50 Bottleneck)."""
    action_range: float = 0.0
    """Per-axis action bound r; 0 takes the environment's (0.95, or 1.0 for Bottleneck)."""

    # --- soft actor-critic ---------------------------------------------------------------
    hidden_dim: int = 128
    """Width of every hidden layer (actor, critic, discriminator)."""
    batch_size: int = 64
    """Transitions per update."""
    lr: float = 3e-4
    """Adam learning rate of actor, critic and discriminator."""
    discount: float = 0.99
    """Discount gamma. (The release's effective value is 0.99 * 0.99 = 0.9801.)"""
    tau: float = 0.005
    """Target-critic averaging rate per update."""
    entropy_coef: float = 0.2
    """SAC's fixed entropy coefficient beta."""
    replay_size: int = 1_000_000
    """Replay capacity in transitions."""
    update_every: int = 2
    """Environment steps per update (the release updates once every 2 steps)."""
    seed_steps: int = 4000
    """Initial steps of uniform random actions before updates start."""

    # --- the skill set -------------------------------------------------------------------
    skills: int = 30
    """Skills at the start (DISCO-DANCE) or throughout (the fixed-count baselines)."""
    max_skills: int = 100
    """Capacity of the skill set; growth stops there."""
    priority: str = "proportional"
    """Skill sampling at reset: proportional (to discriminator error), softmax (release), uniform."""
    priority_floor: float = 0.1
    """Added to every skill's error in proportional sampling, so converged skills keep being run."""
    fifo_length: int = 5
    """Episodes per skill over which its accuracy q(z|s_T) is averaged."""

    # --- DISCO-DANCE guidance --------------------------------------------------------------
    guide: bool = True
    """Use the guide reward (Eq. 5). False gives DIAYN's reward."""
    grow: bool = True
    """Grow the skill set when most skills are discriminable."""
    guide_coef: float = 1e-4
    """alpha, the guide coefficient."""
    epsilon: float = 0.5
    """Accuracy threshold: skills with q(z|s_T) <= epsilon are unconverged (apprentices)."""
    apprentice_weighting: bool = True
    """Weight the guide reward by 1(q <= eps)(1 - q). False: every skill is an apprentice with
    weight 1 (the paper's 'w/o guide coef' ablation, Table 2)."""
    growth_threshold: int = 5
    """rho: grow when fewer than rho skills are unconverged, by rho new skills."""
    stall_steps: int = 0
    """The release's stall fallback (not in the paper): after more than this many env steps
    without growth, with a guide chosen, grow if fewer than 2 rho skills are unconverged, and
    raise rho by rho for good. 0 (the paper): off; the release: 250,000."""
    check_every: int = 10_000
    """Training environment steps between checks of the growth rule."""
    new_skill_init: str = "guide"
    """New skills start as copies of the guide ('guide') or from their random init ('scratch')."""
    walk_fraction: float = 0.2
    """Random-walk length R as a fraction of T (the paper: 0.2). 0 is the 'w/o random walk'
    ablation: the guide is chosen among the skills' terminal states."""
    walk_repeats: int = 5
    """M: rollouts per skill in a guide search."""
    density: str = "knn"
    """Density estimate for the guide search: knn, kde or cells."""
    knn_k: int = 4
    """Neighbours of the kNN density (4 others = the release's k = 5 counting the point itself)."""
    kde_bandwidth: float = 0.0
    """KDE bandwidth; 0 uses Scott's rule."""
    cell_size: float = 0.5
    """Cell side for the cell-count density."""
    efficient_walk: bool = False
    """Appendix B's efficient random walk: converged skills' episodes append R random steps
    whose arrival states queue up for the next guide choice, instead of a separate search."""
    walk_queue: int = 2000
    """Arrival states kept for the efficient random walk."""
    kl_clamp: bool = False
    """Release quirk: clamp the KL to [1, 100] and set values below 10 to 1."""

    # --- the baselines (docs/algorithms/) ----------------------------------------------------
    disdain_members: int = 40
    """DISDAIN: discriminators in the ensemble (paper: 40 on the 2D mazes)."""
    disdain_coef: float = 100.0
    """DISDAIN: lambda, the weight of the ensemble disagreement (paper: 100 on the 2D mazes)."""
    smm_state_coef: float = 0.1
    """SMM: c_s, the weight of the density (state entropy) term (paper: 0.1 on the 2D mazes)."""
    smm_latent_coef: float = 1.0
    """SMM: c_z, the weight of the latent entropy log n."""
    smm_predictor_coef: float = 1.0
    """SMM: c_zs, the weight of the skill predictor's term."""
    smm_urlb_sign: bool = False
    """SMM: add the predictor's cross-entropy as URLB does (issue #29) instead of SMM's +log q(z|s)."""
    smm_vae_lr: float = 1e-2
    """SMM: the VAE's learning rate (URLB)."""
    smm_predictor_lr: float = 1e-3
    """SMM: the skill predictor's learning rate (URLB)."""
    smm_vae_hidden: int = 150
    """SMM: width of the VAE's layers (URLB)."""
    smm_vae_code: int = 128
    """SMM: the VAE's code size (URLB)."""
    smm_vae_beta: float = 0.5
    """SMM: the VAE's KL weight beta (URLB)."""
    aps_skill_dim: int = 5
    """APS: dimension of the skills w and the features phi (paper: 5 on the 2D mazes)."""
    aps_knn_k: int = 10
    """APS: neighbours of the particle entropy, the point itself included (paper: 10 on the 2D mazes)."""
    upside_T: int = 5
    """UPSIDE: steps of a node's directed part (paper: 5 on the 2D mazes)."""
    upside_H: int = 5
    """UPSIDE: uniform random steps of a node's diffusing part (paper: 5 on the 2D mazes)."""
    upside_eta: float = 0.5
    """UPSIDE: the discriminability every child must reach, eta."""
    upside_n_start: int = 2
    """UPSIDE: children a parent starts with, N_start."""
    upside_n_max: int = 8
    """UPSIDE: children a parent can have, N_max."""
    upside_phase: int = 50_000
    """UPSIDE: env steps of training between two decisions on the children (not in the papers)."""
    upside_max_depth: int = 20
    """UPSIDE: the deepest a node may lie (bounds the length of an evaluation trajectory)."""

    # --- evaluation, logging, checkpoints -----------------------------------------------------
    eval_every: int = 100_000
    """Environment steps between coverage evaluations during training."""
    eval_episodes: int = 5
    """Evaluation rollouts per skill."""
    eval_deterministic: bool = False
    """Evaluate with the policy mean instead of sampling (the release samples)."""
    checkpoint_every: int = 100_000
    """Environment steps between checkpoints."""

    # ------------------------------------------------------------------------------------------
    def replace(self, **changes) -> "Config":
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    @classmethod
    def from_dict(cls, values: dict) -> "Config":
        check_keys(values)
        return cls(**values).validated()

    def validated(self) -> "Config":
        _validate(self)
        return self


FIELDS = {f.name: f for f in dataclasses.fields(Config)}
CHOICES = {"method": METHODS, "priority": ("proportional", "softmax", "uniform"),
           "density": ("knn", "kde", "cells"), "new_skill_init": ("guide", "scratch")}


def field_docs() -> dict[str, str]:
    """Each field's docstring (the string written under it in the class body)."""
    import ast
    import inspect
    import textwrap
    body = ast.parse(textwrap.dedent(inspect.getsource(Config))).body[0].body
    return {node.target.id: " ".join(nxt.value.value.split())
            for node, nxt in zip(body, body[1:])
            if isinstance(node, ast.AnnAssign) and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)}


def check_keys(values: dict) -> None:
    for key in values:
        if key not in FIELDS:
            close = difflib.get_close_matches(key, FIELDS, n=3)
            hint = f" Did you mean {' or '.join(close)}?" if close else ""
            raise ConfigError(f"unknown setting {key!r}.{hint} See `discodance train --list-settings`.")


def parse_value(key: str, text: str):
    """Turn the text of ``--set key=value`` into the field's type."""
    check_keys({key: None})
    kind = FIELDS[key].type
    try:
        if kind in ("bool", bool):
            lowered = text.strip().lower()
            if lowered in ("1", "true", "yes", "on"):
                return True
            if lowered in ("0", "false", "no", "off"):
                return False
            raise ValueError
        if kind in ("int", int):
            return int(float(text)) if float(text).is_integer() else int(text)
        if kind in ("float", float):
            return float(text)
        return text
    except ValueError:
        raise ConfigError(f"setting {key}={text!r}: expected {kind}") from None


def apply_overrides(values: dict, pairs: list[str]) -> dict:
    """Apply ``key=value`` strings to a dict of settings."""
    out = dict(values)
    for pair in pairs:
        if "=" not in pair:
            raise ConfigError(f"--set takes key=value, got {pair!r}")
        key, text = pair.split("=", 1)
        out[key.strip()] = parse_value(key.strip(), text.strip())
    return out


def _validate(cfg: Config) -> None:
    def need(ok: bool, message: str):
        if not ok:
            raise ConfigError(message)

    from discodance.presets import VARIANTS
    need(cfg.variant in ("",) + tuple(VARIANTS), f"unknown variant {cfg.variant!r}; known: {', '.join(VARIANTS)}")
    for name, choices in CHOICES.items():
        need(getattr(cfg, name) in choices, f"{name}={getattr(cfg, name)!r} is not one of {', '.join(choices)}")
    for name in ("seeds", "steps", "hidden_dim", "batch_size", "replay_size", "update_every", "skills",
                 "max_skills", "fifo_length", "check_every", "walk_repeats", "knn_k", "eval_every",
                 "eval_episodes", "checkpoint_every", "walk_queue", "growth_threshold"):
        need(getattr(cfg, name) >= 1, f"{name} must be at least 1, got {getattr(cfg, name)}")
    for name in ("lr", "tau", "cell_size"):
        need(getattr(cfg, name) > 0, f"{name} must be positive, got {getattr(cfg, name)}")
    need(cfg.seed >= 0, f"seed must be non-negative, got {cfg.seed}")
    need(0 <= cfg.discount < 1, f"discount must lie in [0, 1), got {cfg.discount}")
    need(0 < cfg.epsilon < 1, f"epsilon must lie in (0, 1), got {cfg.epsilon}")
    need(cfg.tau <= 1, f"tau must be at most 1, got {cfg.tau}")
    need(cfg.entropy_coef >= 0 and cfg.guide_coef >= 0, "entropy_coef and guide_coef must be non-negative")
    need(cfg.priority_floor >= 0, f"priority_floor must be non-negative, got {cfg.priority_floor}")
    need(cfg.stall_steps >= 0, f"stall_steps must be non-negative (0 turns the fallback off), got {cfg.stall_steps}")
    need(not cfg.stall_steps or (cfg.guide and cfg.grow),
         "stall_steps is a fallback of guided growth: it needs guide=true and grow=true (or set stall_steps=0)")
    need(cfg.walk_fraction >= 0, f"walk_fraction must be non-negative, got {cfg.walk_fraction}")
    need(cfg.seed_steps >= 0 and cfg.episode_length >= 0 and cfg.action_range >= 0 and cfg.kde_bandwidth >= 0,
         "seed_steps, episode_length, action_range and kde_bandwidth must be non-negative")
    need(cfg.skills >= 2, f"skills must be at least 2 (a discriminator needs two skills), got {cfg.skills}")
    need(cfg.skills <= cfg.max_skills,
         f"skills={cfg.skills} exceeds max_skills={cfg.max_skills}; raise max_skills")
    need(cfg.batch_size <= cfg.replay_size, "batch_size must not exceed replay_size")
    need(not cfg.efficient_walk or cfg.walk_fraction > 0,
         "efficient_walk needs a random walk: set walk_fraction > 0")
    need(not cfg.efficient_walk or cfg.guide, "efficient_walk is a way to choose the guide: it needs guide=true")
    need(cfg.method not in CONTINUOUS or not (cfg.guide or cfg.grow),
         f"{cfg.method} has continuous skills: guidance and growth need discrete skills (set guide=false grow=false)")
    need(cfg.method != "upside" or not (cfg.guide or cfg.grow),
         "upside grows its own tree: guidance and skill-set growth do not apply (set guide=false grow=false)")
    need(0 < cfg.upside_eta < 1, f"upside_eta must lie in (0, 1), got {cfg.upside_eta}")
    need(cfg.method != "upside" or 1 <= cfg.upside_n_start <= cfg.upside_n_max <= cfg.max_skills,
         "upside needs 1 <= upside_n_start <= upside_n_max <= max_skills")
    for name in ("disdain_members", "aps_skill_dim", "aps_knn_k", "smm_vae_hidden", "smm_vae_code", "upside_T",
                 "upside_H", "upside_phase", "upside_max_depth"):
        need(getattr(cfg, name) >= 1, f"{name} must be at least 1, got {getattr(cfg, name)}")
    need(cfg.aps_knn_k <= cfg.batch_size, f"aps_knn_k={cfg.aps_knn_k} exceeds the batch size {cfg.batch_size}")

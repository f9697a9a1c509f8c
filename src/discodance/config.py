"""The configuration of a run: every setting, with its meaning, its default and its checks.

A run's configuration is built in three layers (see ``discodance.presets``):
the defaults below, the paper's preset for the (method, environment) pair, then the
user's ``--set key=value`` overrides. The resolved result is saved as ``config.json``
in the run directory.

The settings below are those of every method: the run, the environment, the SAC core, the
skill set and DISCO-DANCE's guidance (which any method with a skill accuracy can use). A
method's own settings are a dataclass in its module (``methods/<name>.py: Settings``), held
in ``Config.own``, named ``<method>.<field>`` on the command line (``--set disdain.members=10``)
and nested under the method's name in config.json.
"""

from __future__ import annotations

import dataclasses
import decimal
import difflib
import json
import math
from dataclasses import dataclass

from discodance import methods
from discodance.core.errors import ConfigError
from discodance.skills.guide_selection import DENSITIES
from discodance.skills.skillset import COMPARISONS, CONVERGENCE_TESTS, GROWTH_COUNTS, PRIORITIES


@dataclass
class Config:
    # --- the run -------------------------------------------------------------------------
    env: str = "maze/bottleneck"
    """Environment name, e.g. maze/bottleneck or maze/path/to/map.txt."""
    maze_sha256: str = ""
    """A drawn maze's SHA-256 (set by the run, not by hand): the run trains on its copy of the map,
    maze.txt in the run directory, which is checked against it; the env name's path is a record."""
    method: str = "disco-dance"
    """Skill-discovery method, one of the registry's (methods/__init__.py; `discodance train --help` lists them)."""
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
    ant_gear: float = 0.0
    """The Ant mazes' actuator gear; 0 takes the maze's (30 on ant/u, 10 on ant/pi and ant/empty; the U-maze's
    is uncertain between sources: docs/environments.md)."""
    env_kwargs: str = ""
    """gym/<id>: keyword arguments of gymnasium.make as a JSON object, e.g. '{"ctrl_cost_weight": 0.1}'."""
    position: str = ""
    """gym/<id>: the observation indices the discriminator sees and coverage counts, e.g. 0,1; empty: the
    whole observation (no coverage)."""
    coverage_range: str = ""
    """gym/<id> with a 2-D position: xmin,xmax,ymin,ymax of coverage's 10 x 10 buckets; empty: the
    position's observation bounds where finite, else the range each evaluation observes."""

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
    """SAC's entropy coefficient beta: fixed, or where entropy_tuning is on, its initial value."""
    entropy_tuning: bool = False
    """Tune beta to a target entropy (SAC's automatic temperature) instead of fixing it."""
    target_entropy: float = -0.5
    """With entropy_tuning: the target entropy per action dimension in nats (the target is this
    times |A|): -0.5 as LSD's and METRA's releases, -1 as SAC's paper."""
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
    growth_compare: str = "<"
    """Grow when the count of unconverged skills is '<' rho (the paper's "fewer than") or '<=' rho
    (the release)."""
    convergence_test: str = "mean"
    """A skill is unconverged when the 'mean' of its last fifo_length accuracies is <= epsilon,
    or when 'any' of them is (the release)."""
    growth_count: str = "live"
    """Which unconverged skills the growth rule counts: 'live', all of them; 'frozen', not those
    converged at an earlier growth, for good (the release's converged marks)."""
    stall_steps: int = 0
    """The release's stall fallback (not in the paper): after more than this many env steps
    without growth, with a guide chosen, grow if at most 2 rho skills are counted unconverged,
    and raise rho by rho for good. 0 (the paper): off; the release: 250,000."""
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

    # --- downstream finetuning (docs/finetuning.md; `discodance finetune` sets these) -----------
    task: str = ""
    """The downstream task whose reward trains the policy: a DMC task (env dmc/<task>) or goal (the
    Ant mazes); empty: pretraining, which ignores rewards."""
    init_from: str = ""
    """The pretrained run whose checkpoint initialises a finetuning run; empty with a task: SCRATCH,
    the same networks from a fresh initialisation."""
    init_critic: str = "trunk"
    """What of the pretrained critic a finetuning run keeps: 'trunk' (its first layer, URLB's
    init_from) or 'all-but-last' (every layer but the output); the actor is kept whole."""
    select_episodes: int = 1
    """Rollouts of each pretrained skill (policy mean) whose task return picks the finetuned skill."""
    success_radius: float = 0.5
    """Ant goal reaching: an evaluation succeeds when the torso comes within this obstacle-aware
    distance (m) of the goal at any step of any of its episodes."""

    # --- evaluation, logging, checkpoints -----------------------------------------------------
    eval_every: int = 100_000
    """Environment steps between coverage evaluations during training."""
    eval_episodes: int = 5
    """Evaluation rollouts per skill."""
    eval_deterministic: bool = False
    """Evaluate with the policy mean instead of sampling (the release samples)."""
    checkpoint_every: int = 100_000
    """Environment steps between checkpoints."""
    wandb: str = ""
    """Also log every chunk's metrics and every evaluation to Weights & Biases, in this project
    (pip install 'discodance[wandb]'; WANDB_MODE=offline keeps them on disk); empty: off."""

    own: object = None
    """The method's own settings (``methods/<method>.py: Settings``); None if it has none."""

    # ------------------------------------------------------------------------------------------
    def replace(self, **changes) -> "Config":
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """As config.json holds it: the shared settings, then the method's own under its name."""
        values = {name: getattr(self, name) for name in FIELDS}
        if self.own is not None:
            values[self.method] = dataclasses.asdict(self.own)
        return values

    def to_flat(self) -> dict:
        """Every setting by its command-line name (``disdain.members``)."""
        return flatten(self.to_dict())

    def to_json(self) -> str:
        """config.json: its format version, then the settings."""
        return json.dumps({"format": CONFIG_FORMAT, **self.to_dict()}, indent=2)

    @classmethod
    def from_dict(cls, values: dict) -> "Config":
        """A configuration from config.json (of this version or an earlier one)."""
        found = values.get("format", 1)
        if not isinstance(found, int) or found > CONFIG_FORMAT:
            raise ConfigError(f"format {found!r} is not one this version of discodance reads (it reads "
                              f"{CONFIG_FORMAT} and earlier): upgrade discodance")
        return build(migrate(values)).validated()

    def validated(self) -> "Config":
        _validate(self)
        methods.get(self.method).validate(self)
        return self


FIELDS = {f.name: f for f in dataclasses.fields(Config) if f.name != "own"}
# config.json's format: 2 writes its version ("format"), 1 (no "format") did not.
CONFIG_FORMAT = 2
CHOICES = {"priority": PRIORITIES, "density": DENSITIES,
           "new_skill_init": ("guide", "scratch"), "growth_compare": COMPARISONS,
           "convergence_test": CONVERGENCE_TESTS, "growth_count": GROWTH_COUNTS,
           "init_critic": ("trunk", "all-but-last")}
# Settings of one method, named <method>_<field> before they moved into the method's module.
LEGACY = {f"{m.name}_{f.name}": f"{m.name}.{f.name}" for m in methods.REGISTRY.values() if m.Settings
          for f in dataclasses.fields(m.Settings)}


def own_fields(method_name: str) -> dict:
    settings = methods.get(method_name).Settings
    return {} if settings is None else {f.name: f for f in dataclasses.fields(settings)}


def all_names() -> list[str]:
    """Every setting's command-line name."""
    return list(FIELDS) + [f"{m}.{f}" for m in methods.REGISTRY for f in own_fields(m)]


def flatten(values: dict) -> dict:
    """config.json's layout -> command-line names: {"disdain": {"members": 40}} -> {"disdain.members": 40}."""
    flat = {}
    for key, value in values.items():
        if isinstance(value, dict) and key in methods.REGISTRY:
            flat.update({f"{key}.{field}": v for field, v in value.items()})
        else:
            flat[key] = value
    return flat


# Settings added after runs were made whose behaviour differs from the new default: such a run's
# config.json lacks them and loads with the value it was made with.
BEFORE_ADDED = {"upside.eval_horizon": "execution",  # UPSIDE was evaluated over its whole executions
                # the growth rule was the paper's text, without the release's fallback (these are
                # also Config's defaults)
                "growth_compare": "<", "convergence_test": "mean", "growth_count": "live", "stall_steps": 0}


def migrate(values: dict) -> dict:
    """A config.json of an earlier version in this version's names (command-line layout): the
    baselines' settings, once flat (``disdain_members``), become the method's own
    (``disdain.members``); those of other methods than the run's, which that version wrote for
    every run, are dropped; settings it lacks take the value it ran with (``BEFORE_ADDED``)."""
    values = flatten(values)
    values.pop("format", None)  # (config.json's version, not a setting)
    method = values.get("method", Config.method)
    out = {key: value for key, value in BEFORE_ADDED.items() if "." not in key or key.startswith(method + ".")}
    for key, value in values.items():
        if key in LEGACY:
            if LEGACY[key].startswith(method + "."):
                out[LEGACY[key]] = value
        else:
            out[key] = value
    return out


def build(values: dict) -> Config:
    """A Config from settings by name (either layout); unknown names are refused."""
    values = flatten(values)
    method = methods.get(values.get("method", Config.method))
    own = {}
    for key in [k for k in values if "." in k]:
        prefix, _, field = key.partition(".")
        check_keys({key: None})
        if prefix != method.name:
            raise ConfigError(f"{key} is a setting of {prefix}, and this run's method is {method.name}; "
                              f"drop it or set --method {prefix}")
        own[field] = values.pop(key)
    check_keys(values)
    for key, value in list(values.items()):
        values[key] = _typed(key, value, FIELDS[key].type)
    settings = method.Settings
    if settings is not None:
        kinds = {f.name: f.type for f in dataclasses.fields(settings)}
        own = {key: _typed(f"{method.name}.{key}", value, kinds[key]) for key, value in own.items()}
    return Config(**values, own=settings(**own) if settings else None)


def _typed(key: str, value, kind):
    """``value`` as a setting of type ``kind`` (its name or the type), or a ConfigError: a
    config.json is data and may hold anything (a string for a number, a list, null)."""
    kind = kind if isinstance(kind, str) else kind.__name__
    if kind == "bool" and isinstance(value, bool) or kind == "str" and isinstance(value, str):
        return value
    if kind == "int" and isinstance(value, int) and not isinstance(value, bool):
        return value
    if kind == "int" and isinstance(value, float) and value.is_integer():
        return int(value)
    if kind == "float" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if kind in ("int", "float", "bool", "str"):
        raise ConfigError(f"setting {key}={value!r}: expected {kind}, got {type(value).__name__}")
    return value


def field_docs() -> dict[str, str]:
    """Each setting's docstring (the string written under it in its class), by command-line name."""
    docs = {name: doc for name, doc in _docstrings(Config).items() if name in FIELDS}
    for method in methods.REGISTRY.values():
        if method.Settings:
            docs.update({f"{method.name}.{name}": doc for name, doc in _docstrings(method.Settings).items()})
    return docs


def defaults() -> dict:
    """Every setting's default by command-line name."""
    values = {name: getattr(Config, name) for name in FIELDS}
    for method in methods.REGISTRY.values():
        if method.Settings:
            values.update({f"{method.name}.{k}": v for k, v in dataclasses.asdict(method.Settings()).items()})
    return values


def _docstrings(cls) -> dict[str, str]:
    import ast
    import inspect
    import textwrap
    body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body
    return {node.target.id: " ".join(nxt.value.value.split())
            for node, nxt in zip(body, body[1:])
            if isinstance(node, ast.AnnAssign) and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)}


def _known(key: str) -> bool:
    method, dot, field = key.partition(".")
    if not dot:
        return key in FIELDS
    return method in methods.REGISTRY and field in own_fields(method)


def check_keys(values: dict) -> None:
    """Refuse unknown setting names, naming the closest known ones."""
    for key in values:
        if key in LEGACY:
            raise ConfigError(f"setting {key!r} is now called {LEGACY[key]!r}")
        if not _known(key):
            close = difflib.get_close_matches(key, all_names(), n=3)
            hint = f" Did you mean {' or '.join(close)}?" if close else ""
            raise ConfigError(f"unknown setting {key!r}.{hint} See `discodance train --list-settings`.")


def field_type(key: str) -> str:
    """The type's name of a setting: 'int', 'float', 'bool' or 'str'."""
    check_keys({key: None})
    if "." in key:
        method, _, field = key.partition(".")
        kind = own_fields(method)[field].type
    else:
        kind = FIELDS[key].type
    return kind if isinstance(kind, str) else kind.__name__


def parse_value(key: str, text: str):
    """Turn the text of ``--set key=value`` into the setting's type."""
    kind = field_type(key)
    try:
        if kind == "bool":
            lowered = text.strip().lower()
            if lowered in ("1", "true", "yes", "on"):
                return True
            if lowered in ("0", "false", "no", "off"):
                return False
            raise ValueError
        if kind == "int":  # exactly, also in scientific notation (1e6, 2.5e5)
            number = decimal.Decimal(text)
            if not number.is_finite() or number != number.to_integral_value():
                raise ValueError(text)
            return int(number)
        if kind == "float":
            return float(text)
        return text
    except (ValueError, OverflowError, decimal.InvalidOperation):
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


# The largest value each size may take, and why: checked where a setting is parsed, before any
# program is built (the memory check, training/memory.py, then bounds what the sizes hold together).
# Env-step counters are 32-bit integers of the compiled state: a budget must leave room for the
# chunk and guide search that may overshoot it.
MAX_STEPS = 2_000_000_000
LIMITS = {
    "steps": (MAX_STEPS, "the compiled state counts env steps in 32-bit integers"),
    "seeds": (1024, "the seeds are vmapped in one process; run more as a sweep (--seeds-per-run)"),
    "hidden_dim": (16384, "the paper's widest network is 1,024"),
    "batch_size": (1 << 20, "a larger batch than 2^20 transitions per update"),
    "skills": (100_000, "a skill set larger than this"),
    "max_skills": (100_000, "a skill set larger than this"),
    "episode_length": (1_000_000, "an episode longer than this"),
    "check_every": (10_000_000, "the growth rule is checked between chunks of this many steps"),
    "seed_steps": (MAX_STEPS, "the compiled state counts env steps in 32-bit integers"),
}
# Any other int setting: a 32-bit integer of the compiled program.
INT_LIMIT = (2**31 - 1, "the compiled program holds it as a 32-bit integer")


def _validate(cfg: Config) -> None:
    """The rules of the shared settings; a method's own rules are its ``validate``."""
    def need(ok: bool, message: str):
        if not ok:
            raise ConfigError(message)

    for name, field in FIELDS.items():
        value, kind = getattr(cfg, name), field.type if isinstance(field.type, str) else field.type.__name__
        if kind == "float":
            need(math.isfinite(value), f"{name}={value!r}: must be a finite number")
        if kind == "int":
            limit, why = LIMITS.get(name, INT_LIMIT)
            need(value <= limit, f"{name}={value:,} is more than {limit:,}: {why}")
    if cfg.own is not None:
        for field in dataclasses.fields(cfg.own):
            value, kind = getattr(cfg.own, field.name), field.type if isinstance(field.type, str) else field.type.__name__
            if kind == "float":
                need(math.isfinite(value), f"{cfg.method}.{field.name}={value!r}: must be a finite number")
            if kind == "int":
                need(value <= INT_LIMIT[0], f"{cfg.method}.{field.name}={value:,} is more than {INT_LIMIT[0]:,}: "
                                            f"{INT_LIMIT[1]}")

    for name, choices in CHOICES.items():
        need(getattr(cfg, name) in choices, f"{name}={getattr(cfg, name)!r} is not one of {', '.join(choices)}")
    for name in ("seeds", "steps", "hidden_dim", "batch_size", "replay_size", "update_every", "skills",
                 "max_skills", "fifo_length", "check_every", "walk_repeats", "knn_k", "eval_every",
                 "eval_episodes", "checkpoint_every", "walk_queue", "growth_threshold"):
        need(getattr(cfg, name) >= 1, f"{name} must be at least 1, got {getattr(cfg, name)}")
    for name in ("lr", "tau", "cell_size"):
        need(getattr(cfg, name) > 0, f"{name} must be positive, got {getattr(cfg, name)}")
    need(cfg.seed >= 0, f"seed must be non-negative, got {cfg.seed}")
    need(not cfg.task or not (cfg.guide or cfg.grow),
         f"task={cfg.task!r}: a finetuning run trains one skill on the task's reward, without guidance or "
         f"growth (set guide=false grow=false, as `discodance finetune` does)")
    need(not cfg.init_from or cfg.task, "init_from is for finetuning runs: set a task too (`discodance finetune`)")
    need(cfg.success_radius > 0 and cfg.select_episodes >= 1,
         "success_radius must be positive and select_episodes at least 1")
    need(0 <= cfg.discount < 1, f"discount must lie in [0, 1), got {cfg.discount}")
    need(0 < cfg.epsilon < 1, f"epsilon must lie in (0, 1), got {cfg.epsilon}")
    need(cfg.tau <= 1, f"tau must be at most 1, got {cfg.tau}")
    need(cfg.entropy_coef >= 0 and cfg.guide_coef >= 0, "entropy_coef and guide_coef must be non-negative")
    need(not cfg.entropy_tuning or cfg.entropy_coef > 0,
         "entropy_tuning starts beta at entropy_coef, which must then be positive (e.g. entropy_coef=0.1)")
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

"""The configuration of a run: every setting, with its meaning, its default and its checks.

A run's configuration is built in three layers (see ``discodance.presets``):
the defaults below, the paper's preset for the (method, environment) pair, then the
user's ``--set key=value`` overrides. The resolved result is saved as ``config.json``
in the run directory.

The settings below are those of every method: the run, the environment, the SAC core and the
skill set. Two groups are nested: DISCO-DANCE's guidance (which any method with a skill accuracy
can use), ``methods/guidance.py: GuideSettings`` in ``Config.guide``, named ``guide.<field>`` on
the command line (``--set guide.epsilon=0.3``); and a method's own settings, a dataclass in its
module (``methods/<name>.py: Settings``) in ``Config.own``, named ``<method>.<field>``
(``--set disdain.members=10``). config.json nests each group under its name. Files and names of
earlier versions are read through ``compat.py``.
"""

from __future__ import annotations

import dataclasses
import decimal
import difflib
import json
import math
from dataclasses import dataclass

from discodance import compat, methods
from discodance.core.errors import ConfigError
from discodance.methods import guidance
from discodance.methods.guidance import GuideSettings
from discodance.skills.skillset import PRIORITIES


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

    check_every: int = 10_000
    """Training environment steps between checks of the growth rule (and between the host's logs)."""

    # --- DISCO-DANCE's guidance (methods/guidance.py: GuideSettings) --------------------------
    guide: GuideSettings = dataclasses.field(default_factory=GuideSettings)
    """The guidance settings, ``guide.<field>``: the guide reward, growth, the guide search."""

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
        """As config.json holds it: the shared settings, the guidance settings under ``guide``,
        then the method's own under its name."""
        values = {name: getattr(self, name) for name in FIELDS}
        values[GUIDE] = dataclasses.asdict(self.guide)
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
        return build(compat.migrate(flatten(values))).validated()

    def validated(self) -> "Config":
        _validate(self)
        methods.get(self.method).validate(self)
        return self


GUIDE = "guide"  # the guidance settings' group
FIELDS = {f.name: f for f in dataclasses.fields(Config) if f.name not in ("own", GUIDE)}
# config.json's format: 3 nests the guidance settings, 2 a method's own (compat.py has the history).
CONFIG_FORMAT = 3
CHOICES = {"priority": PRIORITIES, "init_critic": ("trunk", "all-but-last")}


def group_settings(prefix: str):
    """The settings dataclass of a nested group: ``guide`` or a method's (None if it has none)."""
    return GuideSettings if prefix == GUIDE else methods.get(prefix).Settings


def own_fields(prefix: str) -> dict:
    """The fields of a nested group (``guide`` or a method's name) by name."""
    settings = group_settings(prefix)
    return {} if settings is None else {f.name: f for f in dataclasses.fields(settings)}


def _groups() -> list[str]:
    return [GUIDE, *methods.REGISTRY]


def all_names() -> list[str]:
    """Every setting's command-line name."""
    return list(FIELDS) + [f"{g}.{f}" for g in _groups() for f in own_fields(g)]


def flatten(values: dict) -> dict:
    """config.json's layout -> command-line names: {"disdain": {"members": 40}} -> {"disdain.members": 40}."""
    flat = {}
    for key, value in values.items():
        if isinstance(value, dict):  # (no setting's value is a dict: a group)
            flat.update({f"{key}.{field}": v for field, v in value.items()})
        else:
            flat[key] = value
    return flat


def build(values: dict) -> Config:
    """A Config from settings by name (either layout); unknown names are refused."""
    values = flatten(values)
    method = methods.get(values.get("method", Config.method))
    nested = {GUIDE: {}, method.name: {}}
    for key in [k for k in values if "." in k]:
        prefix, _, field = key.partition(".")
        check_keys({key: None})
        if prefix not in nested:
            raise ConfigError(f"{key} is a setting of {prefix}, and this run's method is {method.name}; "
                              f"drop it or set --method {prefix}")
        nested[prefix][field] = values.pop(key)
    check_keys(values)
    for key, value in list(values.items()):
        values[key] = _typed(key, value, FIELDS[key].type)
    groups = {}
    for prefix, given in nested.items():
        settings = group_settings(prefix)
        kinds = {} if settings is None else {f.name: f.type for f in dataclasses.fields(settings)}
        groups[prefix] = settings and settings(**{k: _typed(f"{prefix}.{k}", v, kinds[k]) for k, v in given.items()})
    return Config(**values, guide=groups[GUIDE], own=groups[method.name])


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
    for prefix in _groups():
        if group_settings(prefix):
            docs.update({f"{prefix}.{name}": doc for name, doc in _docstrings(group_settings(prefix)).items()})
    return docs


def defaults() -> dict:
    """Every setting's default by command-line name."""
    values = {name: getattr(Config, name) for name in FIELDS}
    for prefix in _groups():
        if group_settings(prefix):
            values.update({f"{prefix}.{k}": v for k, v in dataclasses.asdict(group_settings(prefix)()).items()})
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
    prefix, dot, field = key.partition(".")
    if not dot:
        return key in FIELDS
    return prefix in _groups() and field in own_fields(prefix)


def check_keys(values: dict) -> None:
    """Refuse unknown setting names, naming the closest known ones."""
    for key in values:
        if key in compat.RENAMED:  # (the command line and the API translate them first)
            raise ConfigError(f"setting {key!r} is now called {compat.RENAMED[key]!r}")
        if not _known(key):
            close = difflib.get_close_matches(key, all_names() + list(compat.RENAMED), n=3)  # (old names too)
            close = list(dict.fromkeys(compat.current_name(name) for name in close))
            hint = f" Did you mean {' or '.join(close)}?" if close else ""
            raise ConfigError(f"unknown setting {key!r}.{hint} See `discodance train --list-settings`.")


def field_type(key: str) -> str:
    """The type's name of a setting: 'int', 'float', 'bool' or 'str'."""
    check_keys({key: None})
    if "." in key:
        prefix, _, field = key.partition(".")
        kind = own_fields(prefix)[field].type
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
    """Apply ``key=value`` strings to a dict of settings (a setting's old name, ``epsilon=0.3``,
    as its current one, ``guide.epsilon``)."""
    out = dict(values)
    for pair in pairs:
        if "=" not in pair:
            raise ConfigError(f"--set takes key=value, got {pair!r}")
        key, text = pair.split("=", 1)
        key = compat.current_name(key.strip())
        out[key] = parse_value(key, text.strip())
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
    for prefix, group in ((GUIDE, cfg.guide), (cfg.method, cfg.own)):
        for field in dataclasses.fields(group) if group is not None else ():
            value, kind = getattr(group, field.name), field.type if isinstance(field.type, str) else field.type.__name__
            if kind == "float":
                need(math.isfinite(value), f"{prefix}.{field.name}={value!r}: must be a finite number")
            if kind == "int":
                need(value <= INT_LIMIT[0], f"{prefix}.{field.name}={value:,} is more than {INT_LIMIT[0]:,}: "
                                            f"{INT_LIMIT[1]}")

    for name, choices in CHOICES.items():
        need(getattr(cfg, name) in choices, f"{name}={getattr(cfg, name)!r} is not one of {', '.join(choices)}")
    for name in ("seeds", "steps", "hidden_dim", "batch_size", "replay_size", "update_every", "skills",
                 "max_skills", "fifo_length", "check_every", "eval_every", "eval_episodes", "checkpoint_every"):
        need(getattr(cfg, name) >= 1, f"{name} must be at least 1, got {getattr(cfg, name)}")
    for name in ("lr", "tau"):
        need(getattr(cfg, name) > 0, f"{name} must be positive, got {getattr(cfg, name)}")
    need(cfg.seed >= 0, f"seed must be non-negative, got {cfg.seed}")
    need(not cfg.task or not guidance.wanted(cfg),
         f"task={cfg.task!r}: a finetuning run trains one skill on the task's reward, without guidance or "
         f"growth (set guide.reward=false guide.grow=false, as `discodance finetune` does)")
    need(not cfg.init_from or cfg.task, "init_from is for finetuning runs: set a task too (`discodance finetune`)")
    need(cfg.success_radius > 0 and cfg.select_episodes >= 1,
         "success_radius must be positive and select_episodes at least 1")
    need(0 <= cfg.discount < 1, f"discount must lie in [0, 1), got {cfg.discount}")
    need(cfg.tau <= 1, f"tau must be at most 1, got {cfg.tau}")
    need(cfg.entropy_coef >= 0, f"entropy_coef must be non-negative, got {cfg.entropy_coef}")
    need(not cfg.entropy_tuning or cfg.entropy_coef > 0,
         "entropy_tuning starts beta at entropy_coef, which must then be positive (e.g. entropy_coef=0.1)")
    need(cfg.priority_floor >= 0, f"priority_floor must be non-negative, got {cfg.priority_floor}")
    need(cfg.seed_steps >= 0 and cfg.episode_length >= 0 and cfg.action_range >= 0,
         "seed_steps, episode_length and action_range must be non-negative")
    need(cfg.skills >= 2, f"skills must be at least 2 (a discriminator needs two skills), got {cfg.skills}")
    need(cfg.skills <= cfg.max_skills,
         f"skills={cfg.skills} exceeds max_skills={cfg.max_skills}; raise max_skills")
    need(cfg.batch_size <= cfg.replay_size, "batch_size must not exceed replay_size")
    guidance.check(cfg.guide, need)

"""Downstream finetuning (docs/finetuning.md): a pretrained run's skill put to work on a task.

A finetuning run is a training run (``training/trainer.py``) whose config names a ``task`` and the
pretrained run it starts from (``init_from``; empty: SCRATCH). It is made by ``start``:

1. the pretrained run's checkpoint is read and checked (method, environment, network shapes);
2. its actor and its critic's trunk (or every critic layer but the output, ``init_critic``)
   replace the fresh networks; the target critic starts equal to the critic, the optimisers fresh;
3. each pretrained skill is rolled out with its policy mean (``select_episodes`` times) in the
   task's environment, and the skill of the highest return is kept; these steps are not counted
   in the budget (the paper, Appendix D.2);
4. the run trains the kept skill on the task reward alone (``objectives/task.py``), evaluating
   its returns every ``eval_every`` steps (``returns.csv``) and at the end (``eval.json``).

Continuous skills (APS) take, instead of 3, the skill inferred by least squares of the task's
reward on the pretrained features over 4,096 transitions of skills from the prior (URLB).
UPSIDE chooses a leaf of its tree, whose ancestors stay frozen (``methods/upside.py:
UpsideTaskLoop``; the method's ``finetune_start`` and ``finetune_skill`` hooks carry its tree).
SCRATCH runs the same networks from their fresh initialisation, with skill 0 (or, for
continuous skills, one from the prior).
Seed i of a finetuning run starts from seed i of the pretrained run. The run resumes like any
other (``discodance train --resume``); the pretrained run is read only when the run starts.
"""

from __future__ import annotations

import json

import jax
import jax.numpy as jnp
import numpy as np

from discodance import envs, methods
from discodance.config import Config
from discodance.core import rundir
from discodance.core.errors import ConfigError
from discodance.core.rundir import EVAL, RETURNS, SELECTION
from discodance.training.trainer import (_EVAL, _INIT, Run, Trainer, actions_of, budgets, load_state, make_env,
                                      new_run, open_run, seed_keys)
from discodance.training.logger import RunLog

# A pretrained snapshot is a run directory: config.json (method, environment, settings) and
# checkpoint.npz (the training state's arrays, named by their path in it, docs/runs.md).
SNAPSHOT_FORMAT = 1
_SELECT = 3  # fold_in tag of the selection rollouts' random stream (beside trainer's _INIT, _GROW, _EVAL)

# SAC's entropy coefficient while finetuning. The pretraining's (0.2 on DMC, 0.6 on Ant) is sized
# for skill rewards of a few nats per step; against a task reward in [0, 1] (DMC) or [-1, 0] (Ant
# goal) per step the uniform policy's bonus (0.2 x 4.2 nats on the cheetah, 0.6 x 5.5 on the Ant)
# outweighs anything the task pays, and SAC keeps the policy uniform. The paper gives no value for
# finetuning (URLB finetunes with DDPG, no entropy term); 0.01 is its DMC value for SMM.
ENTROPY_COEF = 0.01
# Evaluations of the finetuned skill (URLB's protocol: 10 episodes every 10k frames, policy mean).
EVALUATION = {"eval_every": 10_000, "eval_episodes": 10, "eval_deterministic": True}


def finetune_config(pretrained: Config, task: str, init_from: str, steps: int | None = None,
                    overrides: dict | None = None) -> Config:
    """The finetuning run's config: the pretrained run's networks and SAC settings but the
    entropy coefficient (``ENTROPY_COEF``), the task's environment, one skill without guidance
    or growth."""
    known = envs.tasks_of(pretrained.env)
    if task not in known:
        hint = f"{pretrained.env}'s tasks: {', '.join(known)}" if known else \
            "finetuning needs a pretraining on an Ant maze or a DMC domain"
        raise ConfigError(f"task {task!r} does not follow from a run on {pretrained.env}; {hint}")
    method = type(methods.get(pretrained.method))
    if method.make_loop is not methods.Method.make_loop and method.make_task_loop is methods.Method.make_task_loop:
        raise ConfigError(f"finetuning {pretrained.method} is not supported: it trains with its own loop and has "
                          f"no finetuning loop")
    values = {**pretrained.to_dict(), "env": envs.task_env(pretrained.env, task), "task": task,
              "init_from": init_from, "steps": steps or envs.family_of(pretrained.env)[0].finetune_steps, "guide.reward": False, "guide.grow": False,
              "priority": "uniform", "guide.stall_steps": 0, "guide.efficient_walk": False, "variant": pretrained.variant,
              "checkpoint_every": 50_000, "entropy_coef": ENTROPY_COEF, **EVALUATION, **(overrides or {})}
    return Config.from_dict(values)


def check_snapshot(pretrained: Run, cfg: Config, env) -> None:
    """Refuse a pretrained run whose networks the finetuning run's environment cannot take."""
    have = (pretrained.env.obs_dim, pretrained.env.action_dim, pretrained.cfg.hidden_dim, pretrained.cfg.max_skills)
    need = (env.obs_dim, env.action_dim, cfg.hidden_dim, cfg.max_skills)
    mismatch = [f"{k} {a} (pretrained) vs {b}" for k, a, b in zip(("obs_dim", "action_dim", "hidden_dim", "max_skills"),
                                                                   have, need) if a != b]
    if mismatch:
        raise ConfigError(f"{pretrained.dir}'s networks do not fit a finetuning on {cfg.env}: {', '.join(mismatch)}; "
                          f"finetune a run pretrained on the task's own domain, with its network settings")


def transplant(fresh, pretrained, init_critic: str):
    """The finetuning agent: the pretrained actor whole, the pretrained critic's ``trunk`` (or
    every layer but ``out``), the rest of the critic fresh; target = critic; fresh optimisers."""
    kept = ("trunk",) if init_critic == "trunk" else tuple(k for k in fresh.critic if k != "out")
    critic = {name: pretrained.critic[name] if name in kept else layer for name, layer in fresh.critic.items()}
    # (the target a copy: the compiled loop donates its buffers, and one buffer cannot be donated twice)
    return fresh._replace(actor=pretrained.actor, critic=critic, target_critic=jax.tree.map(jnp.array, critic))


def only_skill(skills, chosen):
    """The skill set with one active slot per seed, ``chosen`` (seeds,)."""
    active = np.arange(skills.active.shape[-1])[None, :] == np.asarray(chosen)[:, None]
    return skills._replace(active=active, n_active=np.ones_like(np.asarray(skills.n_active)))


def start(from_dir, task: str, out, steps: int | None = None, scratch: bool = False,
          overrides: dict | None = None) -> "FinetuneTrainer":
    """Create the finetuning run of ``from_dir``'s pretrained skills on ``task`` in ``out``."""
    pretrained = open_run(from_dir)
    cfg = finetune_config(pretrained.cfg, task, "" if scratch else str(from_dir), steps, overrides)
    check_snapshot(pretrained, cfg, make_env(cfg))
    if not scratch:
        pre_state, _ = load_state(pretrained)  # (refuses a run without checkpoint, before anything is made)
    run = new_run(cfg, out, again=True)  # (a finetuning stopped before its first checkpoint starts again)
    try:
        state = run.engine.init(run.keys(_INIT), budgets(cfg))
        selection = {"snapshot_format": SNAPSHOT_FORMAT, "task": task, "init_from": cfg.init_from,
                     "init_critic": cfg.init_critic, "pretrained_steps": None, "seeds": run.seeds}
        discrete, method = run.engine.pieces.discrete, run.engine.pieces.method
        if not scratch:
            state = state._replace(agent=transplant(state.agent, pre_state.agent, cfg.init_critic))
            state = method.finetune_start(state, pre_state)
            selection["pretrained_steps"] = [int(s) for s in np.asarray(pre_state.env_steps)]
        if discrete:
            chosen = np.zeros(cfg.seeds, int)
            if not scratch:  # the skill of the highest task return
                returns = np.asarray(run.engine.skill_returns(state, seed_keys(cfg, _SELECT)))
                returns = np.where(np.asarray(pre_state.skills.active), returns, -np.inf)
                chosen = returns.argmax(-1)
                selection["returns"] = [[None if not np.isfinite(r) else round(float(r), 4) for r in row]
                                        for row in returns]
            selection["chosen"] = [int(c) for c in chosen]
            state = method.finetune_skill(state._replace(skills=only_skill(state.skills, chosen)), chosen)
        else:  # APS: the skill inferred by least squares of the task reward on the features
            skill = infer_skill(run, pretrained, pre_state if not scratch else None, state)
            selection["chosen"] = [[round(float(v), 6) for v in w] for w in skill]
            state = state._replace(method_state=jnp.asarray(skill, jnp.float32))
        rundir.write_json(run.dir / SELECTION, selection)
        if run.engine.warmup_episodes:
            state = run.engine.warmup(state)
    except BaseException:
        run.close()
        raise
    trainer = FinetuneTrainer(run, state, {"chunk": 0, "next_eval": cfg.eval_every,
                                           "next_checkpoint": cfg.checkpoint_every})
    trainer.log = RunLog(run.dir, run.seeds, resume_after_chunk=0, cfg=cfg)  # (rows of a start that never checkpointed go)
    return trainer


def infer_skill(run: Run, pretrained: Run, pre_state, state) -> np.ndarray:
    """(seeds, d) unit skills: for pretrained continuous skills, w = argmin ||f w - r|| over 4,096
    transitions of prior skills in the task, f the objective's ``task_features`` (APS: its unit
    features of s'; METRA: phi(s') - phi(s)), normalised; for SCRATCH (``pre_state`` None), a
    skill from the prior."""
    from discodance.objectives.rewards import least_squares_task
    keys = seed_keys(run.cfg, _SELECT)
    if pre_state is None:
        sample = run.engine.pieces.objective.sample_skill
        return np.stack([np.asarray(sample(k)) for k in keys])
    positions, rewards = run.engine.prior_rollouts(state, keys)  # (seeds, N, T+1, d), (seeds, N, T)
    pretrained_objective = pretrained.engine.pieces.objective
    skills = []
    for i in range(run.cfg.seeds):
        objective = jax.tree.map(lambda x: x[i], pre_state.objective)
        phi = pretrained_objective.task_features(objective, positions[i])
        skills.append(np.asarray(least_squares_task(phi.reshape(-1, phi.shape[-1]), rewards[i].reshape(-1))))
    return np.stack(skills)


def evaluate_task(run: Run, state, chunk: int) -> dict:
    """The finetuned skill's returns per seed under both protocols (``core/types.py: ACTIONS``); on an
    Ant maze also whether an evaluation rollout came within ``success_radius`` of the goal."""
    evaluated = run.engine.evaluate(state, seed_keys(run.cfg, _EVAL, chunk))
    sim = run.env.sim
    out = {}
    for name, result in evaluated.items():
        returns = np.asarray(result["returns"])  # (seeds, E)
        entry = {"return": returns.mean(-1)}
        if sim is not None and sim.goal_distance is not None:
            closest = sim.goal_distance(np.asarray(result["positions"], np.float64)).min(-1)  # (seeds, E)
            entry["success"] = (closest <= run.cfg.success_radius).any(-1)
            entry["closest"] = closest.min(-1)
        out[name] = entry
    return out


class FinetuneTrainer(Trainer):
    """The training loop of a finetuning run: its evaluations are the task's returns."""

    def _evaluate(self) -> dict:
        return evaluate_task(self.run, self.state, self.chunk)

    def _evaluate_and_log(self) -> dict:
        result = self._evaluate()
        steps = self.env_steps
        rows = []
        for i, seed in enumerate(self.run.seeds):
            row = {"chunk": self.chunk, "seed": seed, "env_steps": int(steps[i])}
            for name, entry in result.items():
                row[f"return_{name}"] = round(float(entry["return"][i]), 4)
                if "success" in entry:
                    row[f"success_{name}"] = int(entry["success"][i])
                    row[f"closest_{name}"] = round(float(entry["closest"][i]), 4)
                self.log.writers[i].add_scalar(f"eval/return_{name}", float(entry["return"][i]), int(steps[i]))
            rows.append(row)
        rundir.append_rows(self.run.dir / RETURNS, rows)
        self.last_coverage, self._last_eval = None, (self.chunk, result)
        return result

    def final_evaluation(self) -> dict:
        return write_finetune_eval(self.run, self.state, self._final_result())


def write_finetune_eval(run: Run, state, result: dict) -> dict:
    """eval.json of a finetuning run: each protocol's return per seed, mean and std; on an Ant
    maze the success and, from returns.csv, the first env step each seed's evaluation reached the goal."""
    cfg = run.cfg
    history = rundir.read_table(run.dir / RETURNS)
    protocols = {}
    for name, entry in result.items():
        ret = np.asarray(entry["return"], float)
        summary = {"return": [round(float(r), 4) for r in ret], "mean": round(float(ret.mean()), 4),
                   "std": round(float(ret.std(ddof=1)) if len(ret) > 1 else 0.0, 4)}
        if "success" in entry:
            summary["success"] = [bool(s) for s in entry["success"]]
            summary["reached_at"] = [first_success(history, seed, name) for seed in run.seeds]
        protocols[name] = summary
    selection = json.loads((run.dir / SELECTION).read_text()) if (run.dir / SELECTION).exists() else {}
    own = protocols[actions_of(cfg)]
    summary = {"env": cfg.env, "method": cfg.method, "task": cfg.task, "init": "pretrained" if cfg.init_from else "scratch",
               "init_from": cfg.init_from, "seeds": run.seeds, "skill": selection.get("chosen"),
               "env_steps": [int(s) for s in np.asarray(state.env_steps)], "eval_episodes": cfg.eval_episodes,
               "return": own["return"], "mean": own["mean"], "std": own["std"], "protocols": protocols}
    rundir.write_json(run.dir / EVAL, summary)
    return summary


def first_success(history: list[dict], seed: int, protocol: str) -> int | None:
    """The env steps of the first evaluation of ``seed`` that reached the goal, or None."""
    hits = [int(r["env_steps"]) for r in history if int(r["seed"]) == seed and int(r.get(f"success_{protocol}", 0))]
    return min(hits) if hits else None

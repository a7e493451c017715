"""Train a stable-baselines3 agent (PPO or SAC) on SkidSteer/CourseFollowing-v0.

    skidsteer train --algo ppo --course random --total-timesteps 1000000 --n-envs 2 --out runs/ppo

(``python train.py ...`` at the repository's root is the same command.)

Needs the ``train`` extra (stable-baselines3, torch): ``make demo`` installs it, or
``pip install -c constraints.txt -e '.[train]'``.

Settings come from ``agents/<algo>.yaml`` (or ``--config FILE``), overridden by ``--set KEY=VALUE``
(dotted, e.g. ``--set env.control_rate=20``) and the flags; the environment options are checked
before anything is written. Training courses are procedural (``course: random``); evaluation
(``best_model.zip``) runs over the validation suite's procedural courses (``eval_suite``,
:mod:`agents.suite_eval`) or on one course (``eval_course``). A ``curriculum`` section raises the
procedural courses' difficulty as training goes (``agents/curriculum.py``;
``agents/ppo_pure.yaml``). An ``imitation`` section starts a new run with DAgger rounds, the
waypoint navigator as the expert, before PPO (``agents/imitation.py``;
``agents/ppo_pure_dagger.yaml``): the cloned policy is saved as ``imitation_model.zip`` (with
``imitation_model_vecnormalize.pkl``) and the rounds in ``imitation.json``. ``init_from: MODEL.zip``
starts a new run from that model's weights and statistics with this run's settings, ``init_log_std``
its exploration (``agents/warm_start.py``); as the imitation rounds, it is not repeated when the run
is resumed. ``mirror_passes: N`` (PPO) adds N passes of a left-right symmetry step after each update
(``agents/mirror_ppo.py``). An ``anchor`` section (PPO) adds a behaviour-cloning step towards an
expert's actions on the rollout's states after each update, its step size decaying
(``agents/anchored_ppo.py``). Writes to ``--out`` the resolved ``config.yaml``, ``final_model.zip``,
``vecnormalize.pkl`` (its normalisation statistics), ``best_model.zip`` and
``best_model_vecnormalize.pkl`` (once an evaluation has run; the statistics it was evaluated with),
``curriculum.json`` (with a curriculum: where the difficulty rose), checkpoints and TensorBoard logs
(when tensorboard is installed), and lists what it wrote. A progress bar (tqdm) goes to stderr. The
``--n-envs`` environments run ``--processes`` worker processes of N vehicles each (``--processes
1``: all in this process; ``skidsteer_env.envs.sb3_vector``): a worker's failure names the
environment and the cause. Environment ``k`` is seeded ``--seed + 1000 k`` in every layout.
``--resume CHECKPOINT.zip`` continues a run to ``--total-timesteps`` in all, with the checkpoint's
normalisation statistics, its curriculum level (``curriculum.json``) and its evaluation history
(``evaluations.npz``: ``best_model.zip`` is replaced only by a better one)."""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from agents.policies import normalisation_stats
from agents.settings import TrainSettings
from agents.warm_start import check_saved_model, warm_start
from skidsteer_env.config.base import apply_overrides, load_yaml
from skidsteer_env.errors import ConfigError, SkidSteerError
from skidsteer_env.io import atomic_path, write_json
from skidsteer_env.value_types import count_arg, seed_arg

AGENTS = Path(__file__).resolve().parent
DEFAULT_PROCESSES = 2  # worker processes when --processes is not given (this machine's cores)
LAYOUTS = ("vector", "subproc")
INSTALL_HINT = (
    "training needs the train extra (stable-baselines3, torch): run `make demo`, or "
    "`.venv/bin/python -m pip install -c constraints.txt -e '.[train]'` (constraints.txt pins "
    "the CPU build of torch)"
)


def parse_args(argv: list[str] | None = None, prog: str | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=("ppo", "sac"), default="ppo")
    p.add_argument("--config", default=None, help="YAML settings (default agents/<algo>.yaml)")
    p.add_argument("--course", default=None, help="training course (default: the config's)")
    p.add_argument("--total-timesteps", type=count_arg, default=1_000_000,
                   help="environment steps of the run (with --resume: in all, the "
                   "checkpoint's included)")  # fmt: skip
    p.add_argument("--n-envs", type=count_arg, default=2,
                   help="environments (vehicles) in all, over --processes")  # fmt: skip
    p.add_argument("--processes", type=count_arg, default=None,
                   help=f"worker processes holding the environments (default: "
                   f"{DEFAULT_PROCESSES}, at most --n-envs; 1: all in this process)")  # fmt: skip
    p.add_argument("--layout", choices=LAYOUTS, default="vector",
                   help="vector (default): N environments per process, one round trip per "
                   "worker; subproc: one CheckedSubprocVecEnv worker per environment (the "
                   "earlier layout, for comparison)")  # fmt: skip
    p.add_argument("--seed", type=seed_arg, default=0)
    p.add_argument("--out", default=None, help="output folder (default runs/<algo>)")
    p.add_argument(
        "--resume",
        default=None,
        help="checkpoint .zip to continue from (same --out and --total-timesteps)",
    )
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--no-progress", action="store_true")
    return p.parse_args(argv)


def settings(args: argparse.Namespace) -> dict[str, Any]:
    """The resolved settings as written (the run's ``config.yaml``): file, then --set, then the
    flags; :class:`~agents.settings.TrainSettings` checks them."""
    config = args.config or AGENTS / f"{args.algo}.yaml"
    return resolved(config, args.overrides, args.course) | {"algo": args.algo}


def resolved(config: str | os.PathLike, overrides: list[str], course: str | None) -> dict:
    """A settings file with the ``--set`` overrides and the ``--course`` flag applied (the
    order every training command resolves them in)."""
    cfg = apply_overrides(load_yaml(config), overrides)
    if course:
        cfg = apply_overrides(cfg, {"env.course": course}, "--course")
    return cfg


def make_env(env_kwargs: dict[str, Any], seed: int, rank: int, expert: str | None = None):
    """A worker's environment; ``expert``: with that expert's labels (``ExpertLabels``)."""

    def thunk():
        import gymnasium as gym

        import skidsteer_env.envs  # noqa: F401  (registers the environment)

        env = gym.make("SkidSteer/CourseFollowing-v0", **env_kwargs)
        for wrap in env_wrappers(expert):
            env = wrap(env)
        env.reset(seed=seed + 1000 * rank)
        return env

    return thunk


def env_wrappers(expert: str | None = None) -> list:
    """Each training environment's wrappers, innermost first: the expert's labels
    (``ExpertLabels``, when ``expert`` is set), then SB3's ``Monitor``."""
    from functools import partial

    from stable_baselines3.common.monitor import Monitor

    wrappers: list = []
    if expert:
        from agents.imitation import ExpertLabels

        wrappers.append(partial(ExpertLabels, expert=expert))
    return [*wrappers, Monitor]


def training_env(env_kwargs: dict[str, Any], n_envs: int, seed: int, expert: str | None,
                 layout: str = "vector", processes: int | None = None):  # fmt: skip
    """The training VecEnv: ``n_envs`` environments, environment ``k`` seeded ``seed + 1000 k``
    whatever the layout. ``vector``: N environments per process (``sb3_vector``; ``processes``
    workers, 1 for all in this process); ``subproc``: a ``CheckedSubprocVecEnv`` worker per
    environment (a ``DummyVecEnv`` for one). A worker's failure names the environment."""
    labels = [f"course={env_kwargs.get('course')}, seed {seed + 1000 * k}" for k in range(n_envs)]
    if layout == "vector":
        from skidsteer_env.envs.sb3_vector import make_vec_env

        processes = min(processes or DEFAULT_PROCESSES, n_envs)
        seeds = [seed + 1000 * k for k in range(n_envs)]
        return make_vec_env(env_kwargs, n_envs, processes, seeds, env_wrappers(expert), labels)
    from stable_baselines3.common.vec_env import DummyVecEnv

    from skidsteer_env.envs.vector import CheckedSubprocVecEnv

    makers = [make_env(env_kwargs, seed, k, expert=expert) for k in range(n_envs)]
    return CheckedSubprocVecEnv(makers, labels=labels) if n_envs > 1 else DummyVecEnv(makers)


def build_model(cfg: TrainSettings, venv, out: Path, seed: int, resume: str | None,
                anchored: dict[str, Any] | None = None):  # fmt: skip
    """The SB3 model; ``anchored``: ``AnchoredPPO``'s ``label_log`` and ``anchor``."""
    from stable_baselines3 import PPO, SAC

    tb = str(out / "tb") if importlib.util.find_spec("tensorboard") else None
    policy_kwargs = {"net_arch": cfg.net_arch}
    if cfg.log_std_init is not None:  # initial exploration noise (a residual policy: small)
        policy_kwargs["log_std_init"] = cfg.log_std_init
    extra = _mirror_settings(cfg, venv) | (anchored or {})
    algo = PPO if cfg.algo == "ppo" else SAC
    if anchored:
        from agents.anchored_ppo import AnchoredPPO as algo
    elif extra:
        from agents.mirror_ppo import MirrorPPO as algo
    if resume:
        return algo.load(resume, env=venv, tensorboard_log=tb, device="cpu", **extra)
    common = dict(policy=cfg.policy, env=venv, learning_rate=cfg.learning_rate,
                  gamma=cfg.gamma, batch_size=cfg.batch_size, seed=seed, verbose=1,
                  tensorboard_log=tb, policy_kwargs=policy_kwargs, device="cpu")  # fmt: skip
    if cfg.algo == "ppo":
        return algo(n_steps=cfg.n_steps, n_epochs=cfg.n_epochs, gae_lambda=cfg.gae_lambda,
                   clip_range=cfg.clip_range, ent_coef=cfg.ent_coef,
                   target_kl=cfg.target_kl, **extra, **common)  # fmt: skip
    return SAC(buffer_size=cfg.buffer_size, tau=cfg.tau,
               learning_starts=cfg.learning_starts, **common)  # fmt: skip


def _mirror_settings(cfg: TrainSettings, venv) -> dict[str, Any]:
    """``MirrorPPO``'s arguments when ``mirror_passes`` > 0 (``agents/mirror_ppo.py``), else {}:
    the symmetry passes and the workers' mirror maps."""
    passes = cfg.mirror_passes or 0
    if not passes:
        return {}
    return {"mirror_passes": passes, "mirror_maps": _mirror_maps(venv)}


def _mirror_maps(venv) -> tuple:
    """The workers' own mirror maps (``CourseFollowingEnv.mirror_maps``: their layout of
    observations and actions)."""
    return venv.env_method("mirror_maps", indices=0)[0]


def _check_courses(*options: Mapping[str, Any]) -> None:
    """Each named course of the environments' ``options`` is read (a file that does not exist
    or is no course is refused here, before the run folder is written, not in a worker)."""
    from skidsteer_env.courses import load_course

    for env in options:
        course = env.get("course", "random")
        if isinstance(course, (str, os.PathLike)) and course != "random":
            load_course(course)


def _suite_with_cases(key: str, name: str) -> Any:
    """The suite ``name`` (setting ``key``), which must hold procedural cases (a ConfigError)."""
    from skidsteer_env.courses.suites import load_suite

    suite = load_suite(name)
    if not suite.cases:
        raise ConfigError("train.py", key, "the suite has no procedural case",
                          "a suite with cases, e.g. validation")  # fmt: skip
    return suite


def _check_layout(args: argparse.Namespace) -> None:
    """``--processes``: with the vector layout only, at most ``--n-envs`` (a ConfigError)."""

    if args.processes is None:
        return
    if args.layout != "vector":
        raise ConfigError("train.py", "--processes", f"{args.processes} with --layout "
                          f"{args.layout}", "--processes with --layout vector")  # fmt: skip
    if args.processes > args.n_envs:
        raise ConfigError("train.py", "--processes", f"{args.processes} for --n-envs "
                          f"{args.n_envs}", "at most --n-envs")  # fmt: skip


def _check_train_extra() -> None:
    """A clear error (not a ModuleNotFoundError) when stable-baselines3 or torch is missing."""
    missing = [m for m in ("torch", "stable_baselines3") if importlib.util.find_spec(m) is None]
    if missing:
        raise SystemExit(f"error: {', '.join(missing)} not installed; {INSTALL_HINT}")


def _check_resume(checkpoint: Path, normalize: bool, total: int) -> None:
    """A clear error for a checkpoint that is missing, not an SB3 model, already at ``total``
    steps or without its normalisation statistics (a run resumed with fresh statistics would
    see its observations rescaled)."""
    done = check_saved_model("--resume", checkpoint, normalize)
    if done >= total:
        raise SkidSteerError(
            f"--resume: {checkpoint} has {done} steps, --total-timesteps {total} are done"
        )


def restore_evaluations(callback: Any, path: Path) -> None:
    """Give a resumed run's EvalCallback the evaluations before the stop (``evaluations.npz``),
    so that it keeps their history and replaces ``best_model.zip`` only with a better one."""
    if not path.is_file():
        return
    import numpy as np

    with np.load(path) as data:
        callback.evaluations_timesteps = [int(t) for t in data["timesteps"]]
        callback.evaluations_results = [list(r) for r in data["results"]]
        callback.evaluations_length = [list(n) for n in data["ep_lengths"]]
        if "successes" in data:
            callback.evaluations_successes = [list(x) for x in data["successes"]]
    if callback.evaluations_results:
        callback.best_mean_reward = max(float(np.mean(r)) for r in callback.evaluations_results)


def written(out: Path) -> list[str]:
    """The files in ``out`` (checkpoints and TensorBoard logs summarised by folder; folders a
    callback made but wrote nothing into are left out)."""
    lines = [p.name for p in sorted(out.iterdir()) if p.is_file()]
    for folder in sorted(p for p in out.iterdir() if p.is_dir()):
        n = sum(1 for f in folder.rglob("*") if f.is_file())
        if n:
            lines.append(f"{folder.name}/ ({n} files)")
    return lines


@dataclass
class Plan:
    """A run's checked inputs: everything is read and checked before anything is written."""

    args: argparse.Namespace
    written: dict[str, Any]  # the settings as config.yaml records them
    cfg: TrainSettings
    eval_kwargs: dict[str, Any]
    curriculum: Any
    imitation: Any
    anchor: Any
    expert: str | None
    start: Any  # the warm start (init_from), or None

    @property
    def out(self) -> Path:
        return Path(self.args.out or f"runs/{self.args.algo}")


def plan(args: argparse.Namespace) -> Plan:
    """Every setting and environment option checked (a SkidSteerError or TypeError)."""
    from skidsteer_env.envs.options import CourseFollowingConfig

    written_settings = settings(args)
    cfg = TrainSettings.from_mapping(written_settings)
    CourseFollowingConfig.from_kwargs(cfg.env)
    eval_kwargs = _eval_kwargs(cfg)
    CourseFollowingConfig.from_kwargs(eval_kwargs)
    _check_courses(cfg.env, eval_kwargs)
    if cfg.select_suite is not None:  # its cases score the checkpoints
        _suite_with_cases("select_suite", cfg.select_suite)
    curriculum = _curriculum(cfg)
    imitation = None if args.resume else _imitation(cfg)
    anchor = _anchor(cfg)
    _check_layout(args)
    if args.resume:
        _check_resume(Path(args.resume), cfg.normalize, args.total_timesteps)
    start = None if args.resume else warm_start(cfg)  # a resumed run has its weights
    return Plan(args, written_settings, cfg, eval_kwargs, curriculum, imitation, anchor,
                _expert(imitation, anchor), start)  # fmt: skip


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """Train as the options say (``prog``: the command's name in its help); 0 when done."""
    args = parse_args(argv, prog)
    _check_train_extra()
    try:
        run = plan(args)
    except (SkidSteerError, TypeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = run.out
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(
        yaml.safe_dump(run.written | {"command": sys.argv}, sort_keys=False)
    )
    import torch

    # A small MLP on the CPU gains nothing from intra-op threads, and they contend with the
    # environment workers for the cores: with 2 threads the policy's forward pass took half of
    # the learner process's time during rollouts.
    torch.set_num_threads(1)
    venv, eval_env, anchored = environments(run)
    model = build_model(run.cfg, venv, out, args.seed, args.resume, anchored)
    if run.start is not None:
        run.start.apply(model)
    if run.imitation is not None:
        _imitate(model, venv, run.imitation, out, args.seed)
    steps = args.total_timesteps - (model.num_timesteps if args.resume else 0)
    callbacks, schedule = _callbacks(run, model, venv, eval_env, steps)
    model.learn(steps, callback=callbacks, progress_bar=False,
                reset_num_timesteps=args.resume is None)  # fmt: skip
    model.save(out / "final_model.zip")
    if schedule is not None:
        write_json(out / "curriculum.json", schedule.schedule.state())
    if run.cfg.normalize:
        venv.save(str(out / "vecnormalize.pkl"))
    venv.close()
    eval_env.close()
    print(f"wrote in {out}/: " + ", ".join(written(out)))
    return 0


def environments(run: Plan) -> tuple[Any, Any, dict[str, Any] | None]:
    """The training and evaluation VecEnvs (normalised as the settings say; wrapped for an
    anchor) and the anchored model's extra arguments (None without an anchor)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    args, cfg = run.args, run.cfg
    venv = training_env(dict(cfg.env), args.n_envs, args.seed, run.expert, args.layout,
                        args.processes)  # fmt: skip
    eval_env = DummyVecEnv([evaluation_env(cfg, run.eval_kwargs, args.seed + 99)])
    anchored = None
    if run.anchor is not None:
        from agents.anchored_ppo import ExpertLabelLog, SameDepth

        venv, eval_env = ExpertLabelLog(venv, cfg.n_steps), SameDepth(eval_env)
        anchored = {"label_log": venv, "anchor": run.anchor}
    if cfg.normalize:
        if args.resume:
            venv = VecNormalize.load(str(normalisation_stats(Path(args.resume))), venv)
        elif run.start is not None:
            venv = run.start.normalised(venv)
        else:
            venv = VecNormalize(venv, norm_obs=True, norm_reward=False)
        eval_env = VecNormalize(eval_env, norm_obs=True, norm_reward=False, training=False)
    return venv, eval_env, anchored


def _callbacks(run: Plan, model: Any, venv: Any, eval_env: Any, steps: int):
    """The run's callbacks (evaluation, checkpoints, curriculum, progress) and the
    curriculum's (None without one)."""
    from stable_baselines3.common.callbacks import CheckpointCallback

    from agents.callbacks import Progress, SaveBestStats, SelectOnComposite, SyncedEvaluation

    args, cfg, out = run.args, run.cfg, run.out
    save_every = max(1, cfg.checkpoint_freq // args.n_envs)  # calls, each n_envs steps
    evaluation = SyncedEvaluation(
        eval_env, venv, cfg.normalize, best_model_save_path=str(out), log_path=str(out),
        eval_freq=max(1, cfg.eval_freq // args.n_envs), n_eval_episodes=_eval_episodes(cfg),
        deterministic=True, callback_on_new_best=SaveBestStats(venv, out) if cfg.normalize
        else None,
    )  # fmt: skip
    if args.resume:
        restore_evaluations(evaluation, out / "evaluations.npz")
    callbacks = [
        evaluation,
        CheckpointCallback(save_every, str(out / "checkpoints"), save_vecnormalize=cfg.normalize),
    ]  # fmt: skip
    if cfg.select_suite is not None:  # after the checkpoint it scores
        callbacks.append(SelectOnComposite(out, cfg.select_suite, save_every))
    schedule = None
    if run.curriculum is not None:
        from agents.curriculum import curriculum_callback

        start = model.num_timesteps if args.resume else 0
        record = out / "curriculum.json"
        resumed = json.loads(record.read_text()) if args.resume and record.is_file() else None
        schedule = curriculum_callback(run.curriculum, args.total_timesteps, start,
                                       record=record, resume=resumed)  # fmt: skip
        callbacks.append(schedule)
    if not args.no_progress:
        callbacks.append(Progress(steps))
    return callbacks, schedule


def _curriculum(cfg: TrainSettings):
    """The checked curriculum settings, or None (only procedural courses have a difficulty)."""
    if cfg.curriculum is None:
        return None
    from agents.curriculum import CurriculumConfig
    from skidsteer_env.errors import ConfigError

    if cfg.env.get("course", "random") != "random":
        raise ConfigError("train.py", "curriculum", "set for a fixed course",
                          "a curriculum with env.course: random only")  # fmt: skip
    return CurriculumConfig.from_mapping(cfg.curriculum)


def _imitation(cfg: TrainSettings):
    """The checked DAgger settings, or None (PPO only: the start is a Gaussian policy)."""
    if cfg.imitation is None:
        return None
    from agents.imitation import ImitationConfig, check_expert_for
    from skidsteer_env.errors import ConfigError

    if not cfg.normalize:  # the rounds read raw observations back from VecNormalize
        raise ConfigError("train.py", "imitation", "set with normalize: false", "normalize: true")
    imitation = ImitationConfig.from_mapping(cfg.imitation)
    check_expert_for(imitation.expert, dict(cfg.env))
    return imitation


def _anchor(cfg: TrainSettings):
    """The checked ``anchor`` settings, or None (PPO only)."""
    if cfg.anchor is None:
        return None
    from agents.anchored_ppo import AnchorConfig
    from agents.imitation import check_expert_for

    anchor = AnchorConfig.from_mapping(cfg.anchor)
    check_expert_for(anchor.expert, dict(cfg.env), "anchor.expert")
    return anchor


def _expert(imitation, anchor) -> str | None:
    """The workers' expert (``ExpertLabels``): the DAgger rounds' and the anchor's, one and the
    same when both are set (a ConfigError otherwise)."""
    from skidsteer_env.errors import ConfigError

    experts = {part.expert for part in (imitation, anchor) if part is not None}
    if len(experts) > 1:
        raise ConfigError("train.py", "anchor.expert", f"{anchor.expert}, not imitation.expert "
                          f"{imitation.expert}", "the same expert for both")  # fmt: skip
    return experts.pop() if experts else None


def _imitate(model, venv, imitation, out: Path, seed: int) -> None:
    """DAgger before PPO: the cloned model and its statistics, and the record of the rounds."""
    from agents.imitation import dagger

    mirror = _mirror_maps(venv) if imitation.mirror else None
    write_json(out / "imitation.json", dagger(model, venv, imitation, seed, mirror))
    model.save(out / "imitation_model.zip")
    with atomic_path(out / "imitation_model_vecnormalize.pkl") as tmp:
        venv.save(str(tmp))


def _eval_kwargs(cfg: TrainSettings) -> dict[str, Any]:
    """The held-out evaluation environment's options: training's on the evaluation course
    (with ``eval_suite``: on the suite's first case, to check them)."""
    if cfg.eval_suite is not None:
        from agents.suite_eval import case_options

        suite = _suite_with_cases("eval_suite", cfg.eval_suite)
        return case_options(dict(cfg.env), suite.cases[0], cfg.eval_max_distance)
    held_out = {"course": cfg.eval_course, "max_distance": cfg.eval_max_distance}
    return dict(cfg.env) | held_out | {"randomise": {}}


def evaluation_env(cfg: TrainSettings, eval_kwargs: dict[str, Any], seed: int):
    """The evaluation environment's maker: the course's (``eval_course``), or one that drives
    the suite's cases in turn (``eval_suite``, :mod:`agents.suite_eval`)."""
    if cfg.eval_suite is None:
        return make_env(eval_kwargs, seed, 0)

    def thunk():
        from stable_baselines3.common.monitor import Monitor

        from agents.suite_eval import SuiteEvalEnv

        return Monitor(SuiteEvalEnv(dict(cfg.env), cfg.eval_suite, seed, cfg.eval_max_distance))

    return thunk


def _eval_episodes(cfg: TrainSettings) -> int:
    """Episodes per evaluation: ``eval_episodes``; by default 2 on a course, one pass over a
    suite's cases."""
    if cfg.eval_episodes is not None:
        return cfg.eval_episodes
    if cfg.eval_suite is None:
        return 2
    from skidsteer_env.courses.suites import load_suite

    suite = load_suite(cfg.eval_suite)
    return len(suite.cases) * suite.case_episodes


if __name__ == "__main__":
    sys.exit(main())

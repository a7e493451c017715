"""Train PPO with Ray RLlib on SkidSteer/CourseFollowing-v0: N env runners on this machine or
on a Ray cluster.

    python -m agents.rllib --config agents/ppo_pure.yaml --num-env-runners 2 --out runs/rllib
    python -m agents.rllib --config agents/ppo_pure.yaml --num-env-runners 32 --address auto

Needs the ``rllib`` extra (``pip install -c constraints.txt -e '.[train,rllib]'``); without it
the command says so and exits 2.

The settings are ``train.py``'s (``agents/<name>.yaml``, ``--set KEY=VALUE``), checked the same
way before anything is written: the same environment options (``env``), network widths
(``net_arch``), ``gamma``, ``gae_lambda``, ``learning_rate``, ``clip_range``, ``ent_coef``,
``batch_size`` (the minibatch), ``n_epochs``, and a rollout of ``n_steps`` per vehicle
(``train_batch_size`` = ``n_steps`` x runners x vehicles per runner, as SB3's ``n_steps`` x
``--n-envs``). ``normalize: true`` is RLlib's ``MeanStdFilter`` on observations (SB3's
``VecNormalize`` with ``norm_reward=False``). The SB3-only sections (``imitation``,
``anchor``, ``mirror_passes``, ``init_from``) are refused; a ``curriculum`` is not applied
(procedural courses draw their difficulty from ``[0, random_difficulty]``) and the command
says so.

Each env runner holds ``--envs-per-runner`` vehicles in one process: with ``--vectorize
vector_entry_point`` (default) the environment's own batched ``CourseFollowingVectorEnv``
(RLlib 2.61's ``SingleAgentEnvRunner.make_env`` registers the creator as a Gymnasium
``vector_entry_point`` and calls it with ``num_envs``), with ``sync`` Gymnasium's
``SyncVectorEnv`` of single environments. Vehicle ``k`` (counted over all runners) is seeded
``--seed + 1000 k`` with the batched environment, as ``train.py`` seeds its environment ``k``.

Writes to ``--out`` the resolved ``config.yaml``, ``progress.jsonl`` (one line per training
iteration: steps, episodes, mean return, wall time), RLlib checkpoints in
``checkpoints/step_<N>/`` every ``checkpoint_freq`` steps and ``final/``. ``--resume
CHECKPOINT`` continues from a checkpoint to ``--total-timesteps`` in all (weights, optimiser,
observation statistics and step count); the number of runners may differ from the run's.
:class:`RLlibPolicy` loads a checkpoint's policy to act (deterministic: the mean action).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.settings import TrainSettings
from skidsteer_env.envs import ENV_ID
from skidsteer_env.envs.course_following import CourseFollowingEnv
from skidsteer_env.envs.vector_env import CourseFollowingVectorEnv
from skidsteer_env.errors import ConfigError, SkidSteerError
from skidsteer_env.value_types import count_arg, seed_arg

AGENTS = Path(__file__).resolve().parent
VECTORIZE = ("vector_entry_point", "sync")
SB3_ONLY = ("imitation", "anchor", "init_from")  # sections this recipe cannot carry out
SEED_STRIDE = 1000  # vehicle k's seed is seed + 1000 k (train.py's environment seeds)
INSTALL_HINT = (
    "agents.rllib needs Ray RLlib: `pip install -c constraints.txt -e '.[train,rllib]'` "
    "(ray[rllib] pins gymnasium 1.2.x; use a venv of its own)"
)
STEPS = "num_env_steps_sampled_lifetime"
POLICY = "default_policy"


# ---------------------------------------------------------------------------- the environment
def env_creator(env_config: Any):
    """RLlib's environment creator (``register_env``): ``env_config`` holds the environment's
    options; with ``num_envs`` in it (RLlib's vector entry point) the batched
    :class:`SeededVectorEnv` of that many vehicles, else one environment."""
    options = dict(env_config)
    num_envs = options.pop("num_envs", None)
    if num_envs is None:
        return CourseFollowingEnv(**options)
    runner = int(getattr(env_config, "worker_index", 0) or 0)
    return SeededVectorEnv(num_envs=num_envs, runner=runner, **options)


def register() -> None:
    """Register :func:`env_creator` under the Gymnasium id for RLlib (idempotent)."""
    from ray.tune.registry import register_env

    register_env(ENV_ID, env_creator)


class SeededVectorEnv(CourseFollowingVectorEnv):
    """The batched environment of env runner ``runner`` (1, 2, ...; 0: the driver's):
    ``reset(seed=s)``, RLlib's ``s`` being seed + runner, seeds vehicle ``i`` with ``seed +
    1000 k``, ``k = (runner - 1) num_envs + i`` its index over all runners."""

    def __init__(self, num_envs: int = 1, runner: int = 0, **kwargs: Any) -> None:
        super().__init__(num_envs=num_envs, **kwargs)
        self.runner = runner

    def seeds(self, seed: Any) -> list[int | None]:
        if not isinstance(seed, int | np.integer):
            return super().seeds(seed)
        first = max(self.runner - 1, 0) * self.num_envs
        base = int(seed) - self.runner
        return [base + SEED_STRIDE * (first + i) for i in range(self.num_envs)]


# ---------------------------------------------------------------------------- the settings
def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="python -m agents.rllib", description=__doc__.split("\n")[0])
    p.add_argument("--config", default=str(AGENTS / "ppo.yaml"), help="YAML settings (train.py's)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--course", default=None, help="training course (default: the config's)")
    p.add_argument("--total-timesteps", type=count_arg, default=1_000_000,
                   help="environment steps in all (with --resume: the checkpoint's "
                   "included)")  # fmt: skip
    p.add_argument("--num-env-runners", type=int, default=2,
                   help="env runner processes (0: sample in the driver)")  # fmt: skip
    p.add_argument("--envs-per-runner", type=count_arg, default=1,
                   help="vehicles per env runner, stepped together")  # fmt: skip
    p.add_argument("--vectorize", choices=VECTORIZE, default="vector_entry_point",
                   help="how a runner holds its vehicles (see the module docs)")  # fmt: skip
    p.add_argument("--address", default=None,
                   help="Ray cluster to join (auto, or ray://HOST:PORT); default: a local "
                   "Ray on this machine")  # fmt: skip
    p.add_argument("--seed", type=seed_arg, default=0)
    p.add_argument("--out", default="runs/rllib-ppo", help="output folder")
    p.add_argument("--resume", default=None, help="checkpoint folder to continue from")
    return p.parse_args(argv)


def settings(args: argparse.Namespace) -> dict[str, Any]:
    """The resolved settings (file, --set, --course), as ``train.py`` resolves them."""
    from agents.train import resolved

    return resolved(args.config, args.overrides, args.course)


def checked(args: argparse.Namespace) -> tuple[dict[str, Any], TrainSettings]:
    """The settings as written and checked; a SkidSteerError names what this recipe refuses."""
    from agents.train import _check_courses
    from skidsteer_env.envs.options import CourseFollowingConfig

    written = settings(args)
    cfg = TrainSettings.from_mapping(written | {"algo": written.get("algo", "ppo")})
    if cfg.algo != "ppo":
        raise ConfigError(args.config, "algo", repr(cfg.algo), "ppo (agents.rllib trains PPO)")
    for key in SB3_ONLY:
        if getattr(cfg, key) is not None:
            raise ConfigError(args.config, key, "set", "train.py only (not agents.rllib)")
    if cfg.mirror_passes:
        raise ConfigError(args.config, "mirror_passes", str(cfg.mirror_passes), "0")
    _widths(cfg.net_arch)
    CourseFollowingConfig.from_kwargs(cfg.env)
    _check_courses(cfg.env)
    if args.num_env_runners < 0:
        raise ConfigError("agents.rllib", "--num-env-runners", str(args.num_env_runners), ">= 0")
    if args.resume:
        _check_resume(Path(args.resume), args.total_timesteps)
    return written, cfg


def _check_resume(checkpoint: Path, total: int) -> None:
    """A clear error for a checkpoint folder that is not one of this command's, or is done."""
    record = checkpoint / "skidsteer_steps.json"
    if not (checkpoint / "rllib_checkpoint.json").is_file() or not record.is_file():
        raise SkidSteerError(f"--resume: {checkpoint} is not a checkpoint of agents.rllib "
                             "(no rllib_checkpoint.json and skidsteer_steps.json)")  # fmt: skip
    done = int(json.loads(record.read_text())["steps"])
    if done >= total:
        raise SkidSteerError(
            f"--resume: {checkpoint} has {done} steps, --total-timesteps {total} are done"
        )


def ppo_config(cfg: TrainSettings, args: argparse.Namespace):
    """RLlib's PPOConfig for the run (new API stack)."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    vehicles = max(args.num_env_runners, 1) * args.envs_per_runner
    runners = {
        "num_env_runners": args.num_env_runners,
        "num_envs_per_env_runner": args.envs_per_runner,
        "gym_env_vectorize_mode": args.vectorize,
        "rollout_fragment_length": cfg.n_steps,
        "env_to_module_connector": _mean_std if cfg.normalize else None,
    }
    training = {
        "gamma": cfg.gamma,
        "lambda_": cfg.gae_lambda,
        "lr": cfg.learning_rate,
        "clip_param": cfg.clip_range,
        "entropy_coeff": cfg.ent_coef,
        "train_batch_size_per_learner": cfg.n_steps * vehicles,
        "minibatch_size": cfg.batch_size,
        "num_epochs": cfg.n_epochs,
        # as SB3's PPO: no KL penalty, value loss weight 0.5, gradient norm clipped at 0.5
        "use_kl_loss": False,
        "vf_loss_coeff": 0.5,
        "grad_clip": 0.5,
        "grad_clip_by": "global_norm",
    }
    # SB3's MlpPolicy: separate policy and value networks of these widths, tanh
    model = DefaultModelConfig(
        fcnet_hiddens=_widths(cfg.net_arch), fcnet_activation="tanh", vf_share_layers=False
    )
    return (
        PPOConfig()
        .environment(ENV_ID, env_config=dict(cfg.env))
        .env_runners(**runners)
        .training(**training)
        .rl_module(model_config=model)
        .debugging(seed=args.seed)
    )


def _mean_std(env, spaces=None, device=None):
    """The env-to-module connector of ``normalize: true``: running mean/std of observations."""
    from ray.rllib.connectors.env_to_module.mean_std_filter import MeanStdFilter

    return MeanStdFilter()


def _widths(net_arch: list[int] | dict[str, list[int]]) -> list[int]:
    """The hidden widths of the policy and of the value network (RLlib's default module gives
    both the same widths; SB3's ``{pi: [...], vf: [...]}`` must then name the same)."""
    if not isinstance(net_arch, dict):
        return list(net_arch)
    pi, vf = net_arch.get("pi", [64, 64]), net_arch.get("vf", [64, 64])
    if pi != vf:
        raise ConfigError("agents.rllib", "net_arch", f"pi {pi}, vf {vf}",
                          "the same widths for pi and vf")  # fmt: skip
    return list(pi)


# ---------------------------------------------------------------------------- the run
def _rllib_missing() -> bool:
    """True when RLlib cannot be imported: no Ray, or Ray without the ``rllib`` extra's
    dependencies (the ``ray`` package holds RLlib's code either way)."""
    if importlib.util.find_spec("ray") is None:
        return True
    try:
        import ray.rllib.algorithms.ppo  # noqa: F401
    except ImportError:
        return True
    return False


def main(argv: list[str] | None = None) -> int:
    """Train as the options say; 0 when done, 2 for bad options or a missing RLlib."""
    args = parse_args(argv)
    try:
        written, cfg = checked(args)
    except (SkidSteerError, TypeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if _rllib_missing():
        print(f"error: ray[rllib] is not installed; {INSTALL_HINT}", file=sys.stderr)
        return 2
    if cfg.curriculum is not None:
        print("note: the curriculum section is not applied by agents.rllib; procedural courses "
              "draw their difficulty from [0, random_difficulty]", file=sys.stderr)  # fmt: skip
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    command = {"command": sys.argv, "rllib": vars(args)}
    (out / "config.yaml").write_text(yaml.safe_dump(written | command, sort_keys=False))
    train(cfg, args, out)
    print(f"wrote in {out}/: config.yaml, progress.jsonl, checkpoints/, final/")
    return 0


def train(cfg: TrainSettings, args: argparse.Namespace, out: Path) -> int:
    """Build (or restore) the algorithm and train to ``--total-timesteps``; the steps done."""
    import ray

    ray.init(ignore_reinit_error=True, log_to_driver=False, **_cluster(args))
    register()
    algo = ppo_config(cfg, args).build_algo()
    steps = 0
    if args.resume:
        algo.restore_from_path(str(Path(args.resume).resolve()))
        steps = int(json.loads((Path(args.resume) / "skidsteer_steps.json").read_text())["steps"])
    next_save = (steps // cfg.checkpoint_freq + 1) * cfg.checkpoint_freq
    start = time.perf_counter()
    with (out / "progress.jsonl").open("a") as log:
        while steps < args.total_timesteps:
            result = algo.train()
            steps = int(result["env_runners"].get(STEPS, result.get(STEPS, steps)))
            log.write(json.dumps(_progress(result, steps, time.perf_counter() - start)) + "\n")
            log.flush()
            if steps >= next_save:
                save(algo, out / "checkpoints" / f"step_{steps}", steps)
                next_save = (steps // cfg.checkpoint_freq + 1) * cfg.checkpoint_freq
    save(algo, out / "final", steps)
    algo.stop()
    return steps


def _cluster(args: argparse.Namespace) -> dict[str, Any]:
    """``ray.init``'s arguments: on a cluster, ship this repository's packages to the workers;
    a local Ray shares the file system, and gets a CPU per runner even beyond the cores (each
    runner asks for one: more runners than cores would otherwise wait for ever)."""
    if args.address is None:  # "local": a private instance, whatever other Ray runs here
        return {"address": "local", "num_cpus": max(os.cpu_count() or 1, args.num_env_runners)}
    root = AGENTS.parent
    modules = [str(root / "agents"), str(root / "skidsteer_env")]
    return {"address": args.address, "runtime_env": {"py_modules": modules}}


def _progress(result: dict[str, Any], steps: int, wall: float) -> dict[str, Any]:
    """One line of ``progress.jsonl``."""
    runners = result.get("env_runners", {})
    mean = runners.get("episode_return_mean")
    return {
        "iteration": int(result.get("training_iteration", 0)),
        "steps": steps,
        "episodes": int(runners.get("num_episodes_lifetime", 0)),
        "episode_return_mean": None if mean is None or np.isnan(mean) else float(mean),
        "wall_s": round(wall, 2),
    }


def save(algo, folder: Path, steps: int) -> None:
    """An RLlib checkpoint of the whole algorithm, with the steps done beside it."""
    folder.mkdir(parents=True, exist_ok=True)
    algo.save_to_path(str(folder.resolve()))
    (folder / "skidsteer_steps.json").write_text(json.dumps({"steps": steps}) + "\n")


# ---------------------------------------------------------------------------- the policy
class RLlibPolicy:
    """A checkpoint's policy: ``act(obs)`` is the mean action for one observation, after the
    run's observation filter (when it had one)."""

    def __init__(self, checkpoint: str | Path) -> None:
        from ray.rllib.core.rl_module.rl_module import RLModule

        checkpoint = Path(checkpoint)
        learner = checkpoint / "learner_group" / "learner" / "rl_module" / POLICY
        self.module = RLModule.from_checkpoint(str(learner.resolve()))
        self.filter = _observation_filter(checkpoint)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The mean action (clipped to the action box) for one observation."""
        import torch

        x = np.asarray(obs, dtype=np.float32)
        if self.filter is not None:
            x = np.asarray(self.filter(x, update=False), dtype=np.float32)
        with torch.no_grad():
            out = self.module.forward_inference({"obs": torch.from_numpy(x[None])})
        inputs = out["action_dist_inputs"][0].numpy()  # the Gaussian's means, then log stds
        return np.clip(inputs[: len(inputs) // 2], -1.0, 1.0)


def _observation_filter(checkpoint: Path):
    """The run's observation filter (RLlib's MeanStdFilter, its running statistics as saved
    with the env runner's connectors, frozen), or None for a run without one."""
    import pickle

    from ray.rllib.utils.filter import MeanStdFilter, RunningStat

    state_file = checkpoint / "env_runner" / "env_to_module_connector" / "MeanStdFilter"
    if not (state_file / "state.pkl").is_file():
        return None
    with (state_file / "state.pkl").open("rb") as f:
        state = pickle.load(f)[None]  # the single agent's
    stats = MeanStdFilter(tuple(state["shape"]), demean=state["de_mean_to_zero"],
                          destd=state["de_std_to_one"], clip=state["clip_by_value"])  # fmt: skip
    stats.running_stats = RunningStat.from_state(state["running_stats"][0])
    return stats


if __name__ == "__main__":
    sys.exit(main())

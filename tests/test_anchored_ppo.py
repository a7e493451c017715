"""PPO held near an expert by a decaying cloning step (``agents/anchored_ppo.py``, ``train.py``'s
``anchor`` section), and the expert's labels it reads (``agents.imitation.ExpertLabels``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from tiny_run import TINY, assert_refused

import skidsteer_env  # noqa: F401  (registers the environment)
from skidsteer_env.envs import ENV_ID

# episodes of 1.5 s (30 steps at 20 Hz): rollouts of 64 steps cross resets
OPTIONS = {"course": "random", "random_length": 60.0, "max_episode_time": 1.5,
           "start_perturbation": {"lateral_m": 0.5, "heading_deg": 3.0}}  # fmt: skip


class ObservationExpert(gym.Wrapper):
    """An expert whose label is a known function of the observation it is asked in."""

    def reset(self, **kwargs):
        self._obs, info = self.env.reset(**kwargs)
        return self._obs, info

    def step(self, action):
        self._obs, *rest = self.env.step(action)
        return (self._obs, *rest)

    def expert_action(self) -> np.ndarray:
        return label_of(self._obs[None])[0]


def label_of(obs: np.ndarray) -> np.ndarray:
    return np.tanh(obs[:, :2]).astype(np.float32)


def _model(make_worker, n_envs: int = 1, **anchor):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.anchored_ppo import AnchorConfig, AnchoredPPO, ExpertLabelLog

    log = ExpertLabelLog(DummyVecEnv([make_worker] * n_envs), 64)
    model = AnchoredPPO("MlpPolicy", log, n_steps=64, batch_size=32, learning_rate=1e-3, seed=0,
                        device="cpu", label_log=log, anchor=AnchorConfig(**anchor))  # fmt: skip
    return model, log


@pytest.mark.train("anchored PPO over subprocess workers")
def test_rollout_labels_belong_to_the_states_in_the_buffer_across_workers_and_resets():
    model, _ = _model(lambda: ObservationExpert(gym.make(ENV_ID, **OPTIONS)), n_envs=2)
    model.learn(256)  # two updates of 64 steps x 2 workers; each flattens the buffer by worker
    obs = model._rollout_states()
    assert model.rollout_buffer.episode_starts.sum() >= 2  # the rollout crossed resets
    np.testing.assert_allclose(model.rollout_labels(), label_of(obs), atol=1e-6)
    assert model.anchor_updates == 2


@pytest.mark.train("behaviour cloning of the navigator")
def test_the_cloning_step_takes_the_policy_to_the_navigator_s_actions():
    import torch

    from agents.imitation import ExpertLabels

    # a negligible step inside learn(): the step under test starts from the biased policy
    model, _ = _model(lambda: ExpertLabels(gym.make(ENV_ID, **OPTIONS)), passes=30, weight=1e-6)
    with torch.no_grad():
        model.policy.action_net.bias.copy_(torch.tensor([-0.6, 0.6]))  # far from driving
    model.learn(64)
    labels = model.rollout_labels()
    before = model.clone_step(labels, 3e-3)
    after = model.clone_step(labels, 0.0)  # the loss now, without a step (Adam at rate 0)
    assert before > 0.1
    assert after < 0.1 * before


@pytest.mark.parametrize("by_worker", [False, True])
def test_each_rollout_state_s_successor_is_the_next_state_of_its_worker_s_episode(by_worker):
    from agents.anchored_ppo import successors

    steps, workers = 6, 3
    starts = np.zeros((steps, workers))
    starts[0] = 1
    starts[3, 1] = starts[5, 2] = 1  # worker 1 reset before step 3, worker 2 before step 5
    t, w = np.meshgrid(np.arange(steps), np.arange(workers), indexing="ij")
    step_of, worker_of = (t.T, w.T) if by_worker else (t, w)  # the row's step and worker
    step_of, worker_of = step_of.ravel(), worker_of.ravel()
    nxt = successors(starts, by_worker)
    for row, following in enumerate(nxt):
        step, worker = step_of[row], worker_of[row]
        ends = step == steps - 1 or starts[step + 1, worker] == 1
        if ends:
            assert following == -1
        else:
            assert (step_of[following], worker_of[following]) == (step + 1, worker)


def _chatter_fit(smoothness: float) -> float:
    """A policy fitted to labels that flip sign every step; the mean squared change of its
    action from step to step afterwards."""
    import torch
    from gymnasium import spaces
    from stable_baselines3.common.policies import ActorCriticPolicy

    from agents.imitation import Fit, fit_actor, temporal_change

    torch.manual_seed(0)
    box = spaces.Box(-1.0, 1.0, (2,), np.float32)
    policy = ActorCriticPolicy(box, box, lambda _: 1e-3)
    steps = 200
    flip = np.where(np.arange(steps) % 2 == 0, 1.0, -1.0)
    obs = np.stack([np.linspace(-1, 1, steps), flip], axis=1).astype(np.float32)
    labels = np.stack([0.3 * obs[:, 0], 0.5 * flip], axis=1).astype(np.float32)
    nxt = np.append(np.arange(1, steps), -1)
    fit_actor(policy, obs, labels, Fit(300, 3e-3, 50), np.random.default_rng(0), smoothness, nxt)
    with torch.no_grad():
        return float(temporal_change(policy, torch.as_tensor(obs), np.arange(steps), nxt))


def test_the_smoothness_term_stills_a_policy_that_would_chatter_with_its_labels():
    chatter, smooth = _chatter_fit(0.0), _chatter_fit(10.0)
    assert chatter > 0.5 * 0.5  # the labels' own change is 1.0 per step on one of two actions
    assert smooth < 0.1 * chatter


@pytest.mark.train("anchored PPO with the smoothness term")
def test_each_state_s_successor_holds_the_action_taken_there_and_the_smoothness_term_stills_it():
    options = OPTIONS | {"observation_extras": ["previous_action"]}  # the last 2 entries
    model, _ = _model(lambda: ObservationExpert(gym.make(ENV_ID, **options)), n_envs=2,
                      weight=1e-6, smoothness=10.0, passes=30)  # fmt: skip
    model.learn(128)  # the update flattened the buffer by worker; the rollout crossed resets
    buffer, nxt = model.rollout_buffer, model.rollout_successors()
    obs, actions = model._rollout_states(), buffer.actions.reshape(-1, 2)
    has_next = nxt >= 0
    assert 0 < (~has_next).sum() - 2 <= buffer.episode_starts.sum()  # ends and resets only
    np.testing.assert_allclose(obs[nxt[has_next], -2:], np.clip(actions[has_next], -1, 1),
                               atol=1e-6)  # fmt: skip

    import torch

    from agents.imitation import temporal_change

    def change() -> float:
        with torch.no_grad():
            return float(temporal_change(model.policy, torch.as_tensor(obs), np.arange(len(obs)),
                                         nxt))  # fmt: skip

    before = change()
    model.clone_step(model.rollout_labels(), 3e-3)
    assert change() < 0.5 * before


def test_the_expert_is_queried_once_per_state_however_often_it_is_asked():
    from agents.imitation import ExpertLabels

    def drive(asks: int) -> np.ndarray:
        env = ExpertLabels(gym.make(ENV_ID, **OPTIONS | {"max_episode_time": 10.0}))
        env.reset(seed=3)
        labels = []
        for _ in range(40):
            label = [env.expert_action() for _ in range(asks)]
            labels.append(label[0])
            np.testing.assert_array_equal(label[-1], label[0])
            env.step(label[0])
        return np.array(labels)

    # the navigator's integrators advance once per state: the drive does not depend on asks
    np.testing.assert_array_equal(drive(1), drive(3))


@pytest.mark.train("two anchored PPO trainings, one resumed")
def test_train_with_an_anchor_evaluates_and_goes_on_decaying_after_a_resume(tmp_path):
    from stable_baselines3 import PPO

    from agents import train

    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--out", str(tmp_path), *TINY,
            "--set", "anchor.expert=navigator:slip_limit=0.5", "--set", "anchor.decay=0.5",
            "--set", "mirror_passes=1", "--set", "checkpoint_freq=64",
            "--set", "eval_freq=128", "--set", "eval_max_distance=20.0",
            "--set", "eval_episodes=2"]  # fmt: skip
    assert train.main([*args, "--total-timesteps", "128"]) == 0
    model = PPO.load(tmp_path / "final_model.zip", device="cpu")  # loads as a plain PPO
    assert (model.num_timesteps, model.anchor_updates) == (128, 2)
    checkpoint = tmp_path / "checkpoints" / "rl_model_128_steps.zip"
    # saved after the rollout that reached 128 steps, before the update on it
    saved = PPO.load(checkpoint, device="cpu").anchor_updates
    assert saved == 1
    assert train.main([*args, "--total-timesteps", "256", "--resume", str(checkpoint)]) == 0
    resumed = PPO.load(tmp_path / "final_model.zip", device="cpu")
    assert (resumed.num_timesteps, resumed.anchor_updates) == (256, saved + 2)
    assert len(np.load(tmp_path / "evaluations.npz")["timesteps"]) == 2  # at 128 and 256


@pytest.mark.parametrize(("extra", "fragment"), [
    (["--set", "anchor.weight=0"], "anchor.weight"),
    (["--set", "anchor.decay=1.5"], "anchor.decay"),
    (["--set", "anchor.passes=0"], "anchor.passes"),
    (["--set", "anchor.expert=pilot"], "anchor.expert"),
    (["--set", "anchor.expert=navigator:slip_limit=2"], "slip_limit"),
    (["--set", "anchor.epochs=3"], "anchor.epochs"),
    (["--set", "anchor.expert=assets/policies/ppo_residual/model.zip",
      "--set", "env.action_type=six"], "anchor.expert"),
    (["--config", "agents/ppo_pure_dagger.yaml", "--set", "anchor.expert=navigator:slip_limit=0.5"],
     "the same expert"),
    (["--algo", "sac", "--config", "agents/sac.yaml", "--set", "anchor.weight=1"], "ppo only"),
])  # fmt: skip
def test_bad_anchor_settings_are_refused_before_anything_is_written(tmp_path, capsys, extra,
                                                                   fragment):  # fmt: skip
    out = tmp_path / "o"
    assert_refused(["--out", str(out), *extra], out, capsys, fragment)

# Pure PPO (no navigator inside) on procedural courses, with a curriculum over their difficulty.
#   python train.py --algo ppo --config agents/ppo_pure.yaml --total-timesteps 3000000 --n-envs 2 --out runs/ppo-pure
# Every key can be overridden on the command line: python train.py --set curriculum.threshold=0.7
algo: ppo
env:
  course: random
  random_difficulty: 1.0       # the ceiling; the curriculum sets the range drawn from
  random_length: 400.0
  control_rate: 20.0
  max_episode_time: 150.0      # 400 m at the slowest cruise (4 m/s) is 100 s
  # the benchmark's conditions (skidsteer_env/bench/protocol.py) plus the speed target +-30 %
  randomise: {mass: 0.1, friction: 0.15, soil: 0.3, soc: 0.5, speed: 0.3}
  start_perturbation: {lateral_m: 0.5, heading_deg: 3.0, speed_m_s: 1.0}
  # previous_action: the action_rate reward depends on the last action, which the base
  # observation does not hold (the reward is not Markov in it without this); speed_ahead: the
  # course speed profiles slow down before curves, and the base observation holds only the
  # target where the vehicle is
  observation_extras: [previous_action, speed_ahead]
  reward: {energy: 5.0}        # as the residual policy: energy ~6 % of progress per step
curriculum:                    # agents/curriculum.py
  schedule: success            # raise the difficulty when 80 % of the last 40 episodes finish
  start: 0.1
  end: 1.0
  increment: 0.1
  threshold: 0.8
  window: 40
eval_suite: validation         # best_model.zip: the mean reward over the 20 validation cases
                               # (procedural, a seed range of their own: never trained on,
                               # never in the benchmark; agents/suite_eval.py)
eval_freq: 100000              # ~20 x 400 m of driving per evaluation
checkpoint_freq: 100000
normalize: true
policy: MlpPolicy
learning_rate: 0.0003
n_steps: 2048                  # per worker: 4096 steps (~3.4 min of driving) per update
batch_size: 512
n_epochs: 10
gamma: 0.995                   # ~10 s horizon at 20 Hz (0.99: 5 s) for braking before curves
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
net_arch: [256, 256]
log_std_init: -0.5             # exploration std 0.6 of the torque range at the start

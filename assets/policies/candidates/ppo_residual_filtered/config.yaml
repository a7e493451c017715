algo: ppo
env:
  # the shipped ppo_residual, unchanged, behind the state estimator: under noise its sensed
  # observation entries and its navigator's state come from a Kalman estimate
  # (skidsteer_env/control/estimator.py)
  state_estimator: true
  course: random
  random_difficulty: 0.7
  random_length: 300.0
  control_rate: 20.0
  action_type: residual
  residual_scale: 0.2
  max_episode_time: 90.0
  randomise:
    mass: 0.1
    friction: 0.15
    soil: 0.3
    speed: 0.3
  reward:
    energy: 5.0
eval_course: perryman-a
eval_max_distance: 300.0
eval_freq: 10000
eval_episodes: 2
checkpoint_freq: 50000
normalize: true
policy: MlpPolicy
learning_rate: 0.0003
n_steps: 1024
batch_size: 256
n_epochs: 10
gamma: 0.99
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
net_arch:
- 128
- 128
log_std_init: -1.0
command:
- train.py
- --algo
- ppo
- --config
- agents/ppo_residual.yaml
- --total-timesteps
- '400000'
- --n-envs
- '2'
- --seed
- '0'
- --out
- runs/ppo-residual
- --no-progress

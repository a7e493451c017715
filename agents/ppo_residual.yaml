# Residual PPO on procedural courses: the agent adds left/right torque corrections (up to
# residual_scale x the maximum wheel torque) to the waypoint navigator's, so it starts from a
# policy that already completes courses (Silver et al. 2018, residual policy learning).
#   python train.py --algo ppo --config agents/ppo_residual.yaml --out runs/ppo-residual
# Every key can be overridden on the command line: python train.py --set learning_rate=1e-4
algo: ppo
env:
  course: random
  random_difficulty: 0.7
  random_length: 300.0
  control_rate: 20.0
  action_type: residual
  residual_scale: 0.2
  max_episode_time: 90.0
  randomise: {mass: 0.1, friction: 0.15, soil: 0.3, speed: 0.3}
  # the energy term at its default weight is ~0.05% of progress per step; at 5 it is ~6%, so
  # the agent has a real trade between energy and tracking to learn
  reward: {energy: 5.0}
eval_suite: validation         # best_model.zip: the mean reward over the 20 validation cases
                               # (procedural, a seed range of their own: never trained on,
                               # never in the benchmark; agents/suite_eval.py)
eval_freq: 100000              # ~20 x 400 m of driving per evaluation
checkpoint_freq: 50000
normalize: true              # VecNormalize on observations (rewards left as they are)
policy: MlpPolicy
learning_rate: 0.0003
n_steps: 1024
batch_size: 256
n_epochs: 10
gamma: 0.99
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
net_arch: [128, 128]
log_std_init: -1.0           # exploration std 0.37 of the residual range at the start

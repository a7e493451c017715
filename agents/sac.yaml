# SAC on procedural courses; see ppo.yaml for the environment keys.
algo: sac
env:
  course: random
  random_difficulty: 0.5
  random_length: 300.0
  control_rate: 20.0
  max_episode_time: 90.0
  randomise: {mass: 0.1, friction: 0.15, speed: 0.3}
eval_suite: validation         # best_model.zip: the mean reward over the 20 validation cases
                               # (procedural, a seed range of their own: never trained on,
                               # never in the benchmark; agents/suite_eval.py)
eval_freq: 50000              # ~20 x 400 m of driving per evaluation
checkpoint_freq: 50000
normalize: true
policy: MlpPolicy
learning_rate: 0.0003
buffer_size: 300000
batch_size: 256
gamma: 0.99
tau: 0.005
learning_starts: 5000
net_arch: [256, 256]

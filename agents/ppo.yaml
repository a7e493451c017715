# PPO on procedural courses (SkidSteer/CourseFollowing-v0, course: random).
# Every key can be overridden on the command line: python train.py --set learning_rate=1e-4
algo: ppo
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

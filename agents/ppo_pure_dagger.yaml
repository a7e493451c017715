# Pure PPO (no navigator inside) started from DAgger with the navigator as the expert
# (agents/imitation.py), on procedural courses of every difficulty.
#   python train.py --algo ppo --config agents/ppo_pure_dagger.yaml --total-timesteps 1000000 --n-envs 2 --out runs/ppo-pure-dagger
# Every key can be overridden on the command line: python train.py --set imitation.rounds=6
algo: ppo
env:
  course: random
  random_difficulty: 1.0
  random_length: 400.0
  control_rate: 20.0
  max_episode_time: 150.0      # 400 m at the slowest cruise (4 m/s) is 100 s
  # the benchmark's conditions (skidsteer_env/bench/protocol.py) plus the speed target +-30 %
  randomise: {mass: 0.1, friction: 0.15, soil: 0.3, soc: 0.5, speed: 0.3}
  start_perturbation: {lateral_m: 0.5, heading_deg: 3.0, speed_m_s: 1.0}
  # previous_action: the action_rate reward depends on the last action, and the navigator's
  # torque is low-pass filtered (its last output is the clone's best guess of its state);
  # speed_ahead: the navigator slows before curves from the profile ahead
  observation_extras: [previous_action, speed_ahead]
  # overspeed: the benchmark counts no time under the target's, so faster earns nothing;
  # underspeed: under the target the capped progress sums to the same at any speed
  reward: {energy: 5.0, overspeed: 1.0, underspeed: 1.0}
imitation:                     # agents/imitation.py
  rounds: 4
  steps_per_round: 25000
  beta: 0.5
  epochs: 10
  batch_size: 256
  learning_rate: 0.001
  log_std: -2.0                # PPO's exploration from the clone: std 0.14 of the torque range
  critic_epochs: 10
eval_suite: validation         # best_model.zip: the mean reward over the 20 validation cases
                               # (procedural, a seed range of their own: never trained on,
                               # never in the benchmark; agents/suite_eval.py)
eval_freq: 100000              # ~20 x 400 m of driving per evaluation
checkpoint_freq: 100000
normalize: true
policy: MlpPolicy
learning_rate: 0.0001          # small steps from a policy that already drives
n_steps: 2048
batch_size: 512
n_epochs: 5
gamma: 0.995
gae_lambda: 0.95
clip_range: 0.1
target_kl: 0.02                # an update that moves the clone too far stops early
ent_coef: 0.0
net_arch: [256, 256]
log_std_init: -2.0

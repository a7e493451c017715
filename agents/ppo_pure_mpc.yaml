# Pure PPO (no tracker inside) taught by the tuned MPC, the best classical baseline of the
# held-out suite: DAgger with the MPC as the expert (agents/imitation.py), then PPO held near
# the MPC by a decaying behaviour-cloning anchor (agents/anchored_ppo.py), on procedural courses
# of every difficulty with observation noise drawn per episode. The expert reads the true state
# (a privileged teacher); the learner sees the noisy observation.
#   python train.py --algo ppo --config agents/ppo_pure_mpc.yaml --total-timesteps 500000 --n-envs 2 --out runs/ppo-pure-mpc
# Every key can be overridden on the command line: python train.py --set imitation.rounds=6
algo: ppo
env:
  course: random
  random_difficulty: 1.0
  random_length: 400.0
  control_rate: 20.0
  max_episode_time: 150.0      # 400 m at the slowest cruise (4 m/s) is 100 s
  # the benchmark's conditions (skidsteer_env/bench/protocol.py) plus the speed target +-30 %,
  # and observation noise up to twice the held-out suite's noisy set (0.05)
  randomise: {mass: 0.1, friction: 0.15, soil: 0.3, soc: 0.5, speed: 0.3, observation_noise: 0.1}
  start_perturbation: {lateral_m: 0.5, heading_deg: 3.0, speed_m_s: 1.0}
  observation_extras: [previous_action, speed_ahead]
  # the shipped pure policy's terms: cross-track per metre of progress (the benchmark's
  # tracking figure), no time under the target's (overspeed), no slow driving for free
  reward: {energy: 5.0, overspeed: 1.0, underspeed: 1.0, cross_track: 0.0,
           cross_track_per_metre: 15.0}
imitation:                     # agents/imitation.py
  expert: mpc:tuned
  rounds: 6
  steps_per_round: 25000
  beta: 0.3
  mirror: true
  epochs: 10
  batch_size: 256
  learning_rate: 0.001
  log_std: -2.0                # PPO's exploration from the clone: std 0.14 of the torque range
  critic_epochs: 10
anchor:                        # agents/anchored_ppo.py
  expert: mpc:tuned
eval_suite: validation         # best_model.zip: the mean reward over the 20 validation cases
eval_freq: 100000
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

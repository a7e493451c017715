algo: ppo
env:
  course: random
  random_difficulty: 1.0
  random_length: 400.0
  control_rate: 20.0
  max_episode_time: 150.0
  randomise:
    mass: 0.1
    friction: 0.15
    soil: 0.3
    soc: 0.5
    speed: 0.3
    observation_noise: 0.1
    noise_free_fraction: 0.5
  start_perturbation:
    lateral_m: 0.5
    heading_deg: 3.0
    speed_m_s: 1.0
  observation_extras:
  - previous_action
  - speed_ahead
  reward:
    energy: 5.0
    overspeed: 1.0
    underspeed: 1.0
    cross_track: 0.0
    cross_track_per_metre: 15.0
  state_estimator: true
imitation: null
eval_suite: validation
eval_freq: 100000
checkpoint_freq: 100000
normalize: true
policy: MlpPolicy
learning_rate: 0.0001
n_steps: 2048
batch_size: 512
n_epochs: 5
gamma: 0.995
gae_lambda: 0.95
clip_range: 0.1
target_kl: 0.02
ent_coef: 0.0
net_arch:
- 256
- 256
log_std_init: -2.0
init_from: assets/policies/ppo_pure/model.zip
anchor:
  expert: navigator
command:
- train.py
- --algo
- ppo
- --config
- agents/ppo_pure_dagger.yaml
- --total-timesteps
- '500000'
- --n-envs
- '2'
- --seed
- '0'
- --out
- runs/ppo-v14
- --set
- imitation=null
- --set
- init_from=assets/policies/ppo_pure/model.zip
- --set
- env.reward.cross_track=0.0
- --set
- env.reward.cross_track_per_metre=15.0
- --set
- anchor.expert=navigator
- --set
- env.randomise.observation_noise=0.1
- --set
- env.randomise.noise_free_fraction=0.5
- --set
- env.state_estimator=true
- --no-progress
mirror_average: true

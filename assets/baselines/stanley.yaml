# stanley: tuned settings (agents.policies: `stanley:tuned`).
# Tuned by skidsteer_env.bench.tuning, the same budget for every baseline: the
# defaults plus 8 scrambled-Sobol points (9 evaluations), each 1 episode(s)
# on each of these procedural TRAINING courses (seeds below 2**31-1; no benchmark
# or held-out course):
#   procedural:132898562:0.1:150
#   procedural:283259750:0.26:150
#   procedural:674596697:0.42:150
#   procedural:698137934:0.58:150
#   procedural:1334518890:0.74:150
#   procedural:1445441889:0.9:150
# score: mean paired composite difference from the default navigator (the bench's).
# tuning score -0.023; confirmed on the same courses with fresh
# seeds (bench seed 1, 2 episodes each): +0.047 [+0.038, +0.055] (95 % stratified bootstrap).
policy: stanley
settings:
  stanley_gain: 3.284
  stanley_softening: 4.122
  control_point: 3.539
  yaw_damping: 0.1823
  max_steer: 0.612

# stanley: tuned settings (agents.policies: `stanley:tuned`).
# Tuned by skidsteer_env.bench.tuning, the same budget for every baseline: the
# defaults plus 16 scrambled-Sobol points (17 evaluations), each 1 episode(s)
# on each of these procedural TRAINING courses (seeds below 2**31-1; no benchmark
# or held-out course):
#   procedural:132898562:0.1:400
#   procedural:283259750:0.214:400
#   procedural:674596697:0.329:400
#   procedural:698137934:0.443:400
#   procedural:1334518890:0.557:400
#   procedural:1445441889:0.671:400
#   procedural:895536766:0.786:400
#   procedural:351093381:0.9:400
# score: mean paired composite difference from the default navigator (the bench's).
# tuning score -0.067; confirmed on the same courses with fresh
# seeds (bench seed 1, 2 episodes each): +0.024 [-0.079, +0.111] (95 % stratified bootstrap).
# best tuning point stanley:stanley_gain=4.726,stanley_softening=0.8967,control_point=1.417,yaw_damping=0.212,max_steer=0.5229 (tuning -0.067),
# confirmed against the defaults: +0.226 [+0.106, +0.323]: kept.
policy: stanley
settings:
  stanley_gain: 4.726
  stanley_softening: 0.8967
  control_point: 1.417
  yaw_damping: 0.212
  max_steer: 0.5229

# mpc: tuned settings (agents.policies: `mpc:tuned`).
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
# tuning score +0.098; confirmed on the same courses with fresh
# seeds (bench seed 1, 2 episodes each): +0.083 [+0.030, +0.127] (95 % stratified bootstrap).
# best tuning point mpc:weight_lateral=3.873,weight_heading=3.306,weight_rate_change=7.587,slip_scale=1.17,max_yaw_accel=0.9384,yaw_time_constant=0.3079 (tuning +0.100),
# confirmed against the defaults: -0.066 [-0.220, +0.017]: not kept: the defaults are.
policy: mpc
settings: {}

# navigator-tc: tuned settings (agents.policies: `navigator:tuned`).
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
# tuning score -0.005; confirmed on the same courses with fresh
# seeds (bench seed 1, 2 episodes each): -0.036 [-0.118, +0.013] (95 % stratified bootstrap).
# best tuning point navigator:slip_limit=0.6438,slip_gain=0.3468,slip_speed_floor=2.985,lookahead_time=0.6852,lookahead_min=2.527 (tuning +0.015),
# confirmed against the defaults: -0.021 [-0.244, +0.142]: not kept: the defaults are.
policy: navigator
settings:
  slip_limit: 0.5

# Written by skidsteer_env.bench.suite.heldout_suite; do not edit.
name: heldout
description: 'The benchmark: the seven military courses whole, and 60 procedural courses from the held-out
  seed range (never drawn in training nor used to select a checkpoint), 5 difficulties x 4 condition sets
  x 3 courses.'
courses:
- churchville-b
- perryman-a
- perryman-3
- perryman-1-outer
- munson
- combination
- flat
course_episodes: 10
cases:
- course: procedural:4294967296:0.1:400
  conditions: nominal
  options: {}
- course: procedural:4294967297:0.1:400
  conditions: nominal
  options: {}
- course: procedural:4294967298:0.1:400
  conditions: nominal
  options: {}
- course: procedural:4294967299:0.1:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967300:0.1:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967301:0.1:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967302:0.1:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967303:0.1:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967304:0.1:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967305:0.1:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967306:0.1:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967307:0.1:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967308:0.3:400
  conditions: nominal
  options: {}
- course: procedural:4294967309:0.3:400
  conditions: nominal
  options: {}
- course: procedural:4294967310:0.3:400
  conditions: nominal
  options: {}
- course: procedural:4294967311:0.3:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967312:0.3:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967313:0.3:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967314:0.3:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967315:0.3:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967316:0.3:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967317:0.3:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967318:0.3:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967319:0.3:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967320:0.5:400
  conditions: nominal
  options: {}
- course: procedural:4294967321:0.5:400
  conditions: nominal
  options: {}
- course: procedural:4294967322:0.5:400
  conditions: nominal
  options: {}
- course: procedural:4294967323:0.5:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967324:0.5:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967325:0.5:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967326:0.5:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967327:0.5:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967328:0.5:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967329:0.5:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967330:0.5:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967331:0.5:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967332:0.7:400
  conditions: nominal
  options: {}
- course: procedural:4294967333:0.7:400
  conditions: nominal
  options: {}
- course: procedural:4294967334:0.7:400
  conditions: nominal
  options: {}
- course: procedural:4294967335:0.7:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967336:0.7:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967337:0.7:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967338:0.7:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967339:0.7:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967340:0.7:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967341:0.7:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967342:0.7:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967343:0.7:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967344:0.9:400
  conditions: nominal
  options: {}
- course: procedural:4294967345:0.9:400
  conditions: nominal
  options: {}
- course: procedural:4294967346:0.9:400
  conditions: nominal
  options: {}
- course: procedural:4294967347:0.9:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967348:0.9:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967349:0.9:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4294967350:0.9:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967351:0.9:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967352:0.9:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4294967353:0.9:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967354:0.9:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4294967355:0.9:400
  conditions: noisy
  options:
    observation_noise: 0.05
case_episodes: 1

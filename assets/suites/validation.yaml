# Written by skidsteer_env.bench.suite.validation_suite; do not edit.
name: validation
description: 'Checkpoint selection: 20 procedural courses from the validation seed range, 5 difficulties
  x 4 condition sets.'
courses: []
course_episodes: 1
cases:
- course: procedural:4296015872:0.1:400
  conditions: nominal
  options: {}
- course: procedural:4296015873:0.1:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4296015874:0.1:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4296015875:0.1:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4296015876:0.3:400
  conditions: nominal
  options: {}
- course: procedural:4296015877:0.3:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4296015878:0.3:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4296015879:0.3:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4296015880:0.5:400
  conditions: nominal
  options: {}
- course: procedural:4296015881:0.5:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4296015882:0.5:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4296015883:0.5:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4296015884:0.7:400
  conditions: nominal
  options: {}
- course: procedural:4296015885:0.7:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4296015886:0.7:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4296015887:0.7:400
  conditions: noisy
  options:
    observation_noise: 0.05
- course: procedural:4296015888:0.9:400
  conditions: nominal
  options: {}
- course: procedural:4296015889:0.9:400
  conditions: heavy
  options:
    overrides:
      chassis.mass: 8928.0
- course: procedural:4296015890:0.9:400
  conditions: slippery
  options:
    randomise:
      friction: 0.35
      soil: 0.5
- course: procedural:4296015891:0.9:400
  conditions: noisy
  options:
    observation_noise: 0.05
case_episodes: 1

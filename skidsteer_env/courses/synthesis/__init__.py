"""Synthesis of the built-in course files ``assets/courses/<id>.yaml`` from fixed seeds.

The surveyed geometry of the Aberdeen Test Center courses is not public; their published
descriptions are (docs/COURSES.md: ATC facility pages and test-course descriptions as
used with TOP 1-1-011, e.g. "Perryman A ... 3 mile gravel and clay road ... slopes up to 3
percent ... several sharp curves"; "Churchville: 3-mile and 4-mile winding closed loop courses,
7% to 29% grades"). Each course here is a documented synthesis that follows its description:

* Path: straight segments joined by tangent circular arcs (a polygon with filleted corners, or a
  chain of arcs), sampled every ~2 m. Tight turns have radii of 10-15 m or more (a 9 t skid-steered
  vehicle with a 2 m track turns on that), mild curves hundreds of metres. Stretches of path that
  are not joined by a short arc stay at least :data:`CLEARANCE_M` apart (no crossings).
* Elevation: a height profile along the path, the integral of a smooth random grade signal (a few
  low-frequency sinusoids, saturated for long constant grades, Gaussian-smoothed for vertical
  curves) scaled so that its largest grade equals the course's design grade; grades are reduced
  in tight turns (switchback practice). Closed courses return to their start height.
* Roughness: an ISO 8608 class with a fixed seed; discrete features (potholes, ruts, washboard,
  Belgian block, bumps) where the description names them, with sizes stated as assumptions.
* Soils: segments along the path, from the soil library.
* Speeds: a cruise speed per course (assumed) and a speed profile that slows for curves
  (lateral acceleration :data:`A_LAT` m/s^2) and for feature sections, with :data:`A_LONG` m/s^2
  braking and acceleration between.

The package: :mod:`.geometry` (paths), :mod:`.profiles` (elevation, soils, speeds),
:mod:`.design` (a course's design and its road features), :mod:`.recipes` (the built-in
courses), :mod:`.combination` (the course joined from the others) and :mod:`.writer`:
``write_all()`` (or ``python -m skidsteer_env.courses.synthesis``) regenerates every file;
``course_data(id)`` builds one in memory (the tests check it reproduces the stored file).
"""

"""``python -m skidsteer_env.courses.synthesis``: regenerate the built-in course files."""

from skidsteer_env.courses.synthesis.writer import main

raise SystemExit(main())

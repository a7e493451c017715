"""``python -m skidsteer_env.cli``: the ``skidsteer`` command."""

import sys

from skidsteer_env.cli import main

sys.exit(main())

"""``python train.py ...``: the same command as ``skidsteer train ...`` (:mod:`agents.train`)."""

import sys

from agents.train import main

if __name__ == "__main__":
    sys.exit(main())

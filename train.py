"""Train an SB3 agent on a hev_gym env: ``python train.py --env HEVLap-v0 --algo ppo ...``.

Argument parsing and the run live in :mod:`hev_gym.agents.training` (``python train.py --help``).
"""

import sys

from hev_gym.agents.training import main

if __name__ == "__main__":
    sys.exit(main())

"""``python -m halfcar_gym.scenarios``: list, show and run the scenario suites."""

import sys

from . import main

sys.exit(main())

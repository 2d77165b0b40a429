"""Train a stable-baselines3 agent: a thin call to ``halfcar-gym train`` (see its --help).

.venv/bin/python agents/train.py --algo sac --action-mode force --faults curriculum --seed 0
"""

import sys

from halfcar_gym.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["train", *sys.argv[1:]]))

"""Pretrain the location predictor offline: spectrograms from the simulator -> the agents' predictor -> report.

    python recipes/pretrain_locator.py                                # 40k spectrograms (minutes on 2 cores)
    python recipes/pretrain_locator.py data.train=100000 train.epochs=4
    python recipes/pretrain_locator.py --resume                       # continue an interrupted run

Writes <out_dir>/best.pt (an agent's ``model.locator_checkpoint``), last.pt, logs, report.md/json and locator.png.
"""

import sys

from ksaven.config import recipe_main
from ksaven.pretrain import run_pretraining
from ksaven.pretrain.locator import LocatorPretrainConfig

DEFAULT = "pretrain_locator"  # ksaven/configs/pretrain_locator.yaml


def main(argv=None) -> int:
    return recipe_main(
        LocatorPretrainConfig, run_pretraining, description=__doc__.splitlines()[0], default_config=DEFAULT, argv=argv
    )


if __name__ == "__main__":
    sys.exit(main())

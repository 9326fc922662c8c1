"""Pretrain the vision classifier: the filtered view data set -> ResNet-18 (45 sigmoid scores) -> report.

    python recipes/pretrain_vision.py                                   # the small config (minutes on 2 cores)
    python recipes/pretrain_vision.py --config full                     # the paper's scale (pretrain_vision_full.yaml)
    python recipes/pretrain_vision.py model.threshold=0.6 train.epochs=3
    python recipes/pretrain_vision.py --resume

Builds <data_dir>/vision_<protocol>.npz and vision_unseen.npz when missing (rendering the views), then
writes <out_dir>/best.pt (for ``ClassifierScores``), last.pt, logs, report.md/json and hamming.png.
"""

import sys

from ksaven.config import recipe_main
from ksaven.pretrain import run_pretraining
from ksaven.pretrain.vision import VisionPretrainConfig

DEFAULT = "pretrain_vision"  # ksaven/configs/pretrain_vision.yaml


def main(argv=None) -> int:
    return recipe_main(
        VisionPretrainConfig, run_pretraining, description=__doc__.splitlines()[0], default_config=DEFAULT, argv=argv
    )


if __name__ == "__main__":
    sys.exit(main())

"""Pretrain the audio classifier: spectrograms from the simulator -> ResNet-18 -> report.

    python recipes/pretrain_audio.py                                  # the small config (minutes on 2 cores)
    python recipes/pretrain_audio.py --config full                    # the paper's scale (pretrain_audio_full.yaml)
    python recipes/pretrain_audio.py train.epochs=2 data.train=4000   # overrides
    python recipes/pretrain_audio.py --resume                         # continue an interrupted run

Writes <out_dir>/best.pt (for ``ClassifierScores``), last.pt, logs, report.md/json and confusion.png.
"""

import sys

from ksaven.config import recipe_main
from ksaven.pretrain import run_pretraining
from ksaven.pretrain.audio import AudioPretrainConfig

DEFAULT = "pretrain_audio"  # ksaven/configs/pretrain_audio.yaml


def main(argv=None) -> int:
    return recipe_main(
        AudioPretrainConfig, run_pretraining, description=__doc__.splitlines()[0], default_config=DEFAULT, argv=argv
    )


if __name__ == "__main__":
    sys.exit(main())

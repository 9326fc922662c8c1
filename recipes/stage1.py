"""Stage 1: train an SMT agent (memory 1) with PPO on the pretrained classifiers' scores.

    python recipes/pretrain_audio.py && python recipes/pretrain_vision.py    # first, once
    python recipes/stage1.py                                  # the small config (K-SAVEN, CPU)
    python recipes/stage1.py variant=savi ppo.total_frames=50000
    python recipes/stage1.py --config paper                    # SAVi's sizes, for GPUs (stage1_paper.yaml)
    python recipes/stage1.py --resume

Writes <out_dir>/config.yaml, last.pt and logs.
"""

import sys

from ksaven.config import recipe_main
from ksaven.train.ppo import print_summary
from ksaven.train.stage1 import Stage1Config, run_stage1

DEFAULT = "stage1"  # ksaven/configs/stage1.yaml


def main(argv=None) -> int:
    return recipe_main(
        Stage1Config,
        run_stage1,
        description=__doc__.splitlines()[0],
        default_config=DEFAULT,
        argv=argv,
        show=print_summary,
    )


if __name__ == "__main__":
    sys.exit(main())

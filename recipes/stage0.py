"""Stage 0: an SMT agent imitates the privileged oracle (DAgger), before stage 1's PPO starts from it.

    python recipes/pretrain_audio.py && python recipes/pretrain_vision.py    # first, once
    python recipes/stage0.py                                  # the small config (K-SAVEN, CPU)
    python recipes/stage1.py init_checkpoint=ksaven_runs/stage0/last.pt
    python recipes/stage0.py variant=savi imitation.total_frames=64000

Writes <out_dir>/config.yaml, last.pt (after every round) and logs.
"""

import sys

from ksaven.config import recipe_main
from ksaven.train.ppo import print_summary
from ksaven.train.stage0 import Stage0Config, run_stage0

DEFAULT = "stage0"  # ksaven/configs/stage0.yaml


def main(argv=None) -> int:
    return recipe_main(
        Stage0Config,
        run_stage0,
        description=__doc__.splitlines()[0],
        default_config=DEFAULT,
        argv=argv,
        show=print_summary,
    )


if __name__ == "__main__":
    sys.exit(main())

"""Stage 2: continue a stage-1 SMT agent with a scene memory, what feeds the memory frozen.

    python recipes/stage1.py && python recipes/stage2.py       # the small config (memory 16)
    python recipes/stage2.py memory_size=150 freeze=vision     # the paper's memory; its literal freezing
    python recipes/stage2.py --config paper                    # the paper's settings, for GPUs (stage2_paper.yaml)
    python recipes/stage2.py trainer=imitation                 # DAgger on the oracle's labels instead of PPO
    python recipes/stage2.py --resume

Writes <out_dir>/config.yaml, last.pt and logs.
"""

import sys

from ksaven.config import recipe_main
from ksaven.train.ppo import print_summary
from ksaven.train.stage2 import Stage2Config, run_stage2

DEFAULT = "stage2"  # ksaven/configs/stage2.yaml


def main(argv=None) -> int:
    return recipe_main(
        Stage2Config,
        run_stage2,
        description=__doc__.splitlines()[0],
        default_config=DEFAULT,
        argv=argv,
        show=print_summary,
    )


if __name__ == "__main__":
    sys.exit(main())

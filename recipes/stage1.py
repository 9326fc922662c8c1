"""Stage 1: train an SMT agent (memory 1) with PPO on the pretrained classifiers' scores.

    python recipes/pretrain_audio.py && python recipes/pretrain_vision.py    # first, once
    python recipes/stage1.py                                  # the small config (K-SAVEN, CPU)
    python recipes/stage1.py variant=savi ppo.total_frames=50000
    python recipes/stage1.py --resume

Writes <out_dir>/last.pt and logs.
"""

import sys
from pathlib import Path

from ksaven.config import config_dict, parse_recipe
from ksaven.train.stage1 import Stage1Config, run_stage1

DEFAULT = Path(__file__).parent / "configs" / "stage1.yaml"


def main(argv=None) -> int:
    config, args = parse_recipe(Stage1Config, argv, description=__doc__.splitlines()[0], default_config=DEFAULT)
    if args.print_config:
        print(config_dict(config))
        return 0
    try:
        summary = run_stage1(config, resume=args.resume, progress=not args.quiet)
    except (ValueError, FileNotFoundError) as exc:  # a bad value or a missing file: say which, no traceback
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print({k: round(v, 4) if isinstance(v, float) else v for k, v in summary.items()})
    return 0


if __name__ == "__main__":
    sys.exit(main())

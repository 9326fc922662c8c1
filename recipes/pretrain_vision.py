"""Pretrain the vision classifier: the filtered view data set -> ResNet-18 (45 sigmoid scores) -> report.

    python recipes/pretrain_vision.py                                   # the small config (minutes on 2 cores)
    python recipes/pretrain_vision.py --config recipes/configs/pretrain_vision_full.yaml
    python recipes/pretrain_vision.py model.threshold=0.6 train.epochs=3
    python recipes/pretrain_vision.py --resume

Builds <data_dir>/vision_<protocol>.npz and vision_unseen.npz when missing (rendering the views), then
writes <out_dir>/best.pt (for ``ClassifierScores``), last.pt, logs, report.md/json and hamming.png.
"""

import sys
from pathlib import Path

from ksaven.config import config_dict, parse_recipe
from ksaven.pretrain import run_pretraining
from ksaven.pretrain.vision import VisionPretrainConfig

DEFAULT = Path(__file__).parent / "configs" / "pretrain_vision.yaml"


def main(argv=None) -> int:
    config, args = parse_recipe(VisionPretrainConfig, argv, description=__doc__.splitlines()[0], default_config=DEFAULT)
    if args.print_config:
        print(config_dict(config))
        return 0
    try:
        run_pretraining(config, resume=args.resume, progress=not args.quiet)
    except (ValueError, FileNotFoundError) as exc:  # a bad value or a missing file: say which, no traceback
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

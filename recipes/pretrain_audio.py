"""Pretrain the audio classifier: spectrograms from the simulator -> ResNet-18 -> report.

    python recipes/pretrain_audio.py                                  # the small config (minutes on 2 cores)
    python recipes/pretrain_audio.py --config recipes/configs/pretrain_audio_full.yaml   # the paper's scale
    python recipes/pretrain_audio.py train.epochs=2 data.train=4000   # overrides
    python recipes/pretrain_audio.py --resume                         # continue an interrupted run

Writes <out_dir>/best.pt (for ``ClassifierScores``), last.pt, logs, report.md/json and confusion.png.
"""

import sys
from pathlib import Path

from ksaven.config import config_dict, parse_recipe
from ksaven.pretrain import run_pretraining
from ksaven.pretrain.audio import AudioPretrainConfig

DEFAULT = Path(__file__).parent / "configs" / "pretrain_audio.yaml"


def main(argv=None) -> int:
    config, args = parse_recipe(AudioPretrainConfig, argv, description=__doc__.splitlines()[0], default_config=DEFAULT)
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

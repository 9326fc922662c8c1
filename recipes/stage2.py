"""Stage 2: continue a stage-1 SMT agent with a scene memory, what feeds the memory frozen.

    python recipes/stage1.py && python recipes/stage2.py       # the small config (memory 16)
    python recipes/stage2.py memory_size=150 freeze=vision     # the paper's memory; its literal freezing
    python recipes/stage2.py --resume

Writes <out_dir>/last.pt and logs.
"""

import sys
from pathlib import Path

from ksaven.config import config_dict, parse_recipe
from ksaven.train.stage2 import Stage2Config, run_stage2

DEFAULT = Path(__file__).parent / "configs" / "stage2.yaml"


def main(argv=None) -> int:
    config, args = parse_recipe(Stage2Config, argv, description=__doc__.splitlines()[0], default_config=DEFAULT)
    if args.print_config:
        print(config_dict(config))
        return 0
    try:
        summary = run_stage2(config, resume=args.resume, progress=not args.quiet)
    except (ValueError, FileNotFoundError) as exc:  # a bad value or a missing file: say which, no traceback
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print({k: round(v, 4) if isinstance(v, float) else v for k, v in summary.items()})
    return 0


if __name__ == "__main__":
    sys.exit(main())

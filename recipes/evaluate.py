"""Evaluate agents on the test splits: mean [95% interval] per split, over episodes and agent seeds.

    python recipes/evaluate.py                                        # random and oracle, 1000 episodes per split
    python recipes/evaluate.py agents=[random,ksaven_runs/stage2/last.pt] compare=[ksaven_runs/stage2/last.pt,random]
    python recipes/evaluate.py agent_seeds=[0,1,2] splits=[UH/US] num_episodes=200
    python recipes/evaluate.py 'agents=[random,"ksaven=runs/s0/last.pt,runs/s1/last.pt"]'  # one row, 2 seeds

The same evaluation as ``ksaven evaluate`` (ksaven.evaluate.recipe.evaluate_agents). Writes
<out_dir>/<agent>/<split>.jsonl (<agent>/seed<k>/ with several agent seeds), table.md/csv/tex/json,
comparison.md (with compare) and config.yaml. A rerun resumes: episodes already in the JSONL files are not run
again.
"""

import sys

from ksaven.config import recipe_main
from ksaven.evaluate.recipe import EvaluateConfig, print_evaluation, run_evaluate

DEFAULT = "evaluate"  # ksaven/configs/evaluate.yaml


def main(argv=None) -> int:
    return recipe_main(
        EvaluateConfig,
        run_evaluate,
        description=__doc__.splitlines()[0],
        default_config=DEFAULT,
        argv=argv,
        show=print_evaluation,
    )


if __name__ == "__main__":
    sys.exit(main())

"""The experiment grid behind the paper's tables: variants x seeds x protocols (and sound families), resumable.

    python recipes/experiments.py                      # the laptop grid: 8 variants, 1 seed, strict (hours, 2 CPUs)
    python recipes/experiments.py variants=[savi,audiogoal] num_houses=6 audio_spectrograms=48 audio_epochs=1 \\
        stage1_frames=48 stage2_frames=24 num_envs=4 frames_per_batch=24 splits=[UH/US] num_episodes=3 \\
        eval_envs=3 out_dir=ksaven_runs/tiny          # a tiny grid (a minute or two): checks the whole chain
    python recipes/experiments.py seeds=[0,1,2] protocols=[strict,paper] families=[default,shuffled]
    python recipes/experiments.py --config paper       # the paper's scale, GPUs (experiments_paper.yaml)

Each cell (variant, training seed, protocol, families) trains stage 1 (recipes/stage1.py) and stage 2
(recipes/stage2.py; the SMT variants) and evaluates its final checkpoint on the splits; the classifiers
(recipes/pretrain_audio.py, pretrain_vision.py) are trained once per protocol and sound families, random and
oracle evaluated once. Rerunning the same command (or an extended grid) skips what is finished and resumes
what is not. Writes under <out_dir>: config.yaml, classifiers/, references/, cells/ and tables/ (table1,
table2, stages, protocols, families as .md, .csv, .tex; tables.md and tables.json). See ksaven.experiments.
"""

import sys

from ksaven.config import recipe_main
from ksaven.experiments import ExperimentsConfig, print_tables, run_experiments

DEFAULT = "experiments"  # ksaven/configs/experiments.yaml


def main(argv=None) -> int:
    return recipe_main(
        ExperimentsConfig,
        run_experiments,
        description=__doc__.splitlines()[0],
        default_config=DEFAULT,
        argv=argv,
        show=print_tables,
    )


if __name__ == "__main__":
    sys.exit(main())

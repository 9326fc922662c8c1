# Evaluation (the defaults of ksaven.evaluate.recipe.EvaluateConfig): the random and oracle agents on the
# four test splits, 1000 episodes each, one agent seed. agents also takes training checkpoints (the last.pt
# of recipes/stage1.py or stage2.py), "LABEL=PATH" to name a row, and "LABEL=PATH1,PATH2,..." for one row over
# several training seeds' checkpoints; several agent_seeds make each row the mean over seeds with a two-level
# bootstrap interval; compare: [A, B] (two of the agents) writes their paired difference to comparison.md.
out_dir: ksaven_runs/evaluate
agents: [random, oracle]
splits: [SH/HS, SH/US, UH/HS, UH/US]
num_episodes: 1000
num_envs: 32
agent_seeds: [0]
greedy: false
temperature: 1.0  # trained agents sample from softmax(logits / temperature) (1: their own distribution)
audio_checkpoint: null
vision_checkpoint: null
world_seed: 0
num_houses: 85
data: ""  # "": ksaven's houses; soundspaces:ROOT: a SoundSpaces 1 root (then splits: its own, e.g. [val])
episode_seed: 0
object_split: default
compare: []
workers: 2  # processes playing the (agent, split, seed) runs at once (1: in this process)

# The experiment grid at the paper's scale, for GPU machines (not run on a laptop): 85 houses, the paper's
# 300 M frames per agent (100 M stage 1 + 200 M stage 2, as stage1_paper.yaml and stage2_paper.yaml), a
# memory of 150, SAVi's d_model 256 / 8 heads with ResNet encoders, full-width classifiers on 1.2 M
# spectrograms, 1000 episodes per test split. Both protocols and the sound-family control: 3 settings x 8
# variants = 24 runs of 300 M frames; drop protocols/families to the first for the main tables alone.
out_dir: ksaven_runs/experiments_paper
seeds: [0]              # [0, 1, 2]: rows become the mean over training seeds, with a two-level bootstrap
protocols: [strict, paper]
families: [default, shuffled]
num_houses: 85
audio_spectrograms: 1200000
audio_epochs: 30
audio_width: 64
audio_workers: 8
vision_epochs: 30
vision_width: 64
classifier_patience: 4
stage1_frames: 100000000
stage2_frames: 200000000
frames_per_batch: 2400   # 150 steps x 16 envs
epochs: 2                # SAVi's PPO
minibatches: 2
lr: 0.00025
curriculum: []           # the paper's starts throughout
num_envs: 16
memory_size: 150
checkpoint_every: 50
device: cuda             # the networks on the GPU; the env steps on the CPU
model:
  d_model: 256
  heads: 8
  vision_kind: resnet
  audio_kind: resnet
num_episodes: 1000

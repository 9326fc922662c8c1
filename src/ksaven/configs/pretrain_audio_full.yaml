# The paper's scale: 1.2 M training and 0.3 M test spectrograms, a full-width ResNet-18 (width 64).
# About 12 GB of float16 spectrograms; meant for a GPU machine or a long CPU run.
out_dir: ksaven_runs/pretrain_audio_full
data:
  train: 1200000
  val: 30000
  test: 240000
  unheard: 60000
  shard_size: 10000
  workers: 8
model:
  width: 64
train:
  batch_size: 256
  epochs: 30
  patience: 4
  num_workers: 4

# The paper's network: a full-width ResNet-18 (width 64) on 128 x 128 views, trained longer.
out_dir: ksaven_runs/pretrain_vision_full
model:
  width: 64
train:
  batch_size: 128
  epochs: 30
  patience: 4
  num_workers: 4

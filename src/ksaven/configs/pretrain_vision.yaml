# The vision classifier's small config (the defaults of ksaven.pretrain.vision.VisionPretrainConfig):
# every filtered view of the seen houses, a ResNet-18 of width 16, 16 epochs: about 20 minutes on 2 CPU
# cores once the views are rendered (a few minutes more the first time).
out_dir: ksaven_runs/pretrain_vision
data_dir: ksaven_runs/data   # vision_<protocol>.npz and vision_unseen.npz (built when missing)
data:
  protocol: strict      # strict: seen houses; paper: all houses
  val_share: 0.1        # training houses held out for early stopping
  augment: true         # flips, shifts of up to `shift` pixels, colour jitter
  shift: 8
  jitter: 0.2
  split_seed: 0
  world_seed: 0
  num_houses: 85
  world: ""             # '': ksaven's houses; soundspaces:ROOT: a root whose scenes have .house files
model:
  width: 16
  stem: image
  threshold: 0.5        # the paper's class cut-off
  weights: ''           # a state-dict file to start from ('' = from scratch; no ImageNet weights ship)
train:
  lr: 0.001
  weight_decay: 0.0
  batch_size: 64
  epochs: 16
  patience: 3
  seed: 0
  num_workers: 0
  threads: null
  logger: csv

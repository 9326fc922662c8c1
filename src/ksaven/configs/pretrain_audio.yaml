# The audio classifier's small config (the defaults of ksaven.pretrain.audio.AudioPretrainConfig):
# 16k training spectrograms, a ResNet-18 of width 32; minutes on 2 CPU cores.
out_dir: ksaven_runs/pretrain_audio
data_dir: ''            # '' = <out_dir>/data
data:
  protocol: strict      # strict: seen houses + heard objects; paper: all houses + all 21 objects
  object_split: default # which five objects are unheard
  families: default     # default | shuffled (the acoustic control)
  train: 16000
  val: 2000
  test: 4000            # heard objects, unseen houses, test clips
  unheard: 2000         # unheard objects, unseen houses, test clips
  shard_size: 2000
  workers: 2
  seed: 0
  world_seed: 0
  num_houses: 85
  world: ""            # "": ksaven's houses; soundspaces:ROOT: a SoundSpaces root's sounds and RIRs
model:
  channels: 3           # 3 = log-mel L, R + GCC-PHAT; 2 = log-mel only
  width: 32
  stem: image
  weights: ''           # a state-dict file to start from ('' = from scratch; no ImageNet weights ship)
train:
  lr: 0.001
  weight_decay: 0.0
  batch_size: 128
  epochs: 8
  patience: 2
  seed: 0
  num_workers: 0
  threads: null
  logger: csv

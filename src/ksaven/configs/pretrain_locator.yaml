# The location predictor trained offline (the defaults of ksaven.pretrain.locator.LocatorPretrainConfig):
# 40k spectrograms with the object's offset and the DRR, the agents' predictor (a ResNet-18 of width 16).
out_dir: ksaven_runs/pretrain_locator
data_dir: ''            # '' = <out_dir>/data
data:
  protocol: strict      # strict: seen houses + heard objects; paper: all houses + all 21 objects
  object_split: default
  families: default
  train: 40000
  val: 2000             # seen houses
  test: 2000            # unseen houses
  unheard: 0
  shard_size: 2000
  workers: 2
  seed: 1               # other draws than the audio classifier's (seed 0)
  world_seed: 0
  num_houses: 85
  world: ""            # "": ksaven's houses; soundspaces:ROOT: a SoundSpaces root's sounds and RIRs
model:
  width: 16             # the agents' model.location_width
  ears: mid-side        # the agents' model.ears
train:
  lr: 0.001
  weight_decay: 0.0
  batch_size: 128
  epochs: 6
  patience: 2
  seed: 0
  num_workers: 0
  threads: null
  logger: csv

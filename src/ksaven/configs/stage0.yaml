# Stage 0, the small config (the defaults of ksaven.train.stage0.Stage0Config): the student imitates the
# privileged oracle, DAgger-style, before PPO (not in the paper: a laptop budget learns far more per frame
# from a teacher's labels than from reward). It reads the checkpoints of recipes/pretrain_audio.py and
# recipes/pretrain_vision.py; recipes/stage1.py starts from its last.pt (init_checkpoint=...).
out_dir: ksaven_runs/stage0
variant: ksaven
audio_checkpoint: ksaven_runs/pretrain_audio/best.pt
vision_checkpoint: ksaven_runs/pretrain_vision/best.pt
num_envs: 16
max_steps: 500
world_seed: 0
num_houses: 85
data: ""  # "": ksaven's houses; soundspaces:ROOT (or soundspaces/mp3d:ROOT, soundspaces/replica:ROOT): a SoundSpaces 1 root
families: default
model:                  # must be the model of the stages after it
  d_model: 64
  heads: 4
  encoder_layers: 1
  decoder_layers: 1
  vision_kind: cnn
  audio_kind: cnn
  location_width: 16
  hidden: 128
  ears: mid-side
  view: resize
  knowledge_graph: paper  # or a triples file (.csv / .jsonl) from `ksaven kg build`, or your own
  locator_checkpoint: ''  # '' = trained with the agent; a `ksaven pretrain locator` best.pt: loaded, frozen
  gen_init: torch  # the GENs' initialisation: torch (PyTorch's default) or glorot (Kipf's, ksaven.modules.gen)
imitation:
  total_frames: 32000
  frames_per_batch: 1600
  teacher: [1.0, 0.5, 0.25, 0.0]   # the probability the oracle's action is taken, one round each (DAgger's beta)
  epochs: 4             # passes over every round's frames after each round, in minibatches of batch_size:
  batch_size: 256       # as many updates as 8 passes of 512 at half the compute (docs/learning.md)
  lr: 0.0005
  eps: 1.0e-05
  max_grad_norm: 1.0
  value_coef: 0.5       # the critic learns GAE's targets, so PPO starts with one
  location_coef: 1.0
  drr_coef: 1.0
  location_lr: 0.001
  location_max_grad_norm: 1.0
  gamma: 0.99
  lmbda: 0.95
  seed: 0
  logger: csv
  device: cpu
  overrule_stop: false  # true: while collecting, a Stop the oracle would not call is overruled by its action
  temperature: 1.0      # the student samples from softmax(logits / T) while collecting
  teacher_faces_goal: false  # true: the oracle's plan ends at a heading that sees the goal (its Stops in view)
  labels: plan          # plan: the plan's next action; optimal: any action that begins an optimal plan

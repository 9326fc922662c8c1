# Stage 1, the small config (the defaults of ksaven.train.stage1.Stage1Config): K-SAVEN with a narrow SMT
# (d_model 64) and CNN encoders, 16 envs, 128k frames (about 20 min on 2 CPU cores), four PPO epochs of four
# minibatches at 5e-4, and training episodes that start near the goal early on (the curriculum). It reads
# the checkpoints of recipes/pretrain_audio.py and recipes/pretrain_vision.py.
out_dir: ksaven_runs/stage1
variant: ksaven
audio_checkpoint: ksaven_runs/pretrain_audio/best.pt
vision_checkpoint: ksaven_runs/pretrain_vision/best.pt
num_envs: 16
max_steps: 500
world_seed: 0
num_houses: 85
data: ""  # "": ksaven's houses; soundspaces:ROOT (or soundspaces/mp3d:ROOT, soundspaces/replica:ROOT): a SoundSpaces 1 root
families: default   # the env's sounds: default | shuffled (the control, heard through an audio classifier of those sounds)
init_checkpoint: ""  # a stage-0 checkpoint (recipes/stage0.py) to start from; "": fresh weights
model:
  d_model: 64
  heads: 4
  encoder_layers: 1
  decoder_layers: 1
  vision_kind: cnn
  audio_kind: cnn
  location_width: 16
  hidden: 128
  ears: mid-side        # the audio networks read mid + side of the ears; left-right: as they are (the paper)
  view: resize          # the vision encoder reads the whole view at 64 x 64 (SAVi's resize); crop: its centre
  knowledge_graph: paper  # or a triples file (.csv / .jsonl) from `ksaven kg build`, or your own
  locator_checkpoint: ''  # '' = trained with the agent; a `ksaven pretrain locator` best.pt: loaded, frozen
  gen_init: torch  # the GENs' initialisation: torch (PyTorch's default) or glorot (Kipf's, ksaven.modules.gen)
ppo:
  total_frames: 128000
  frames_per_batch: 1600
  epochs: 4             # SAVi: 2 epochs of 2 minibatches at 2.5e-4 (the paper configs)
  minibatches: 4
  clip_epsilon: 0.2
  value_coef: 0.5
  value_detached: false  # true: the value loss trains the critic head alone (as stage 0's); SAVi's trains the whole network
  entropy_coef: 0.05
  lr: 0.0005
  eps: 1.0e-05
  max_grad_norm: 0.2
  gamma: 0.99
  lmbda: 0.95
  location_coef: 1.0
  drr_coef: 1.0
  location_lr: 0.001
  location_max_grad_norm: 1.0  # the location predictor's own clip (SAVi: its own optimiser); the policy's is max_grad_norm
  checkpoint_every: 10
  eval_every: 10
  eval_episodes: 16
  seed: 0
  logger: csv
  curriculum:           # [until this fraction of total_frames, start at most this many metres from the goal]
    - [0.25, 6.0]
    - [0.5, 10.0]       # then the paper's starts (more than 4 m, median 9 m)
  device: cpu           # cpu or cuda (the env steps on the CPU either way)
  collector_workers: 1  # >1: TorchRL MultiSyncCollector processes sharing num_envs (on 2 cores, +5-8%)


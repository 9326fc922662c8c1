# Stage 2, the small config (the defaults of ksaven.train.stage2.Stage2Config): from recipes/stage1.py's
# checkpoint, a memory of 16 entries (the paper: 150), everything feeding the memory entry frozen.
out_dir: ksaven_runs/stage2
stage1_checkpoint: ksaven_runs/stage1/last.pt
variant: ksaven
memory_size: 16
freeze: entry
audio_checkpoint: ksaven_runs/pretrain_audio/best.pt
vision_checkpoint: ksaven_runs/pretrain_vision/best.pt
num_envs: 16
max_steps: 500
world_seed: 0
num_houses: 85
data: ""  # "": ksaven's houses; soundspaces:ROOT (or soundspaces/mp3d:ROOT, soundspaces/replica:ROOT): a SoundSpaces 1 root
families: default  # the env's sounds: the stage-1 run's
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
  total_frames: 48000   # 16k did not win back what the switch to a 16-entry memory costs (docs/training.md)
  frames_per_batch: 1600
  epochs: 2             # SAVi's PPO: stage 2 fine-tunes (stage 1's 4 x 4 at 5e-4 undid what stage 1 learned)
  minibatches: 2
  clip_epsilon: 0.2
  value_coef: 0.5
  value_detached: false  # true: the value loss trains the critic head alone (as stage 0's); SAVi's trains the whole network
  entropy_coef: 0.05
  lr: 0.00025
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
  curriculum: []        # the paper's starts throughout
  device: cpu           # cpu or cuda (the env steps on the CPU either way)
  collector_workers: 1  # >1: TorchRL MultiSyncCollector processes sharing num_envs (on 2 cores, +5-8%)

trainer: ppo            # ppo (the paper) or imitation: DAgger on the oracle's labels, with the memory (not the paper's)
imitation:              # read only with trainer=imitation (ksaven.train.imitation.ImitationConfig)
  total_frames: 16000
  frames_per_batch: 1600
  teacher: [0.5, 0.0]   # the probability the oracle's action is taken, one round each (DAgger's beta)
  epochs: 4
  batch_size: 512
  lr: 0.0005
  eps: 1.0e-05
  max_grad_norm: 1.0
  value_coef: 0.5
  location_coef: 1.0
  drr_coef: 1.0
  location_lr: 0.001
  location_max_grad_norm: 1.0
  gamma: 0.99
  lmbda: 0.95
  seed: 0
  logger: csv
  device: cpu
  overrule_stop: false
  temperature: 1.0
  teacher_faces_goal: false
  labels: plan

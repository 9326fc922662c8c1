# The experiment grid, laptop-sized (the defaults of ksaven.experiments.ExperimentsConfig): every trainable
# variant of the paper's Tables 1 and 2, one training seed, the strict protocol, the default sounds, at a
# laptop's scale per cell (12 houses, 32k + 38.4k frames of PPO, 100 episodes per test split). Several seeds make
# each row the mean over seeds; a second protocol or families=[default, shuffled] adds the side-by-side tables.
out_dir: ksaven_runs/experiments
variants: [audiogoal, audioobjectgoal, savi, ksaven-gen-b, ksaven-gen-v, ksaven-both-gens, ksaven-both-gens-drr-delta, ksaven]
seeds: [0]
protocols: [strict]     # strict: classifiers on seen houses + heard objects; paper: all houses + all objects
families: [default]     # default | shuffled (the sound-family control)
world_seed: 0
num_houses: 12
audio_spectrograms: 4000  # training spectrograms; val, test and unheard a quarter each
audio_epochs: 4
audio_width: 32
audio_workers: 2
vision_epochs: 6
vision_width: 16
classifier_patience: 3
stage1_frames: 32000
stage2_frames: 38400    # the GRU baselines train stage 1 for stage1_frames + stage2_frames
frames_per_batch: 1600
epochs: 4               # stage 1's PPO: the small config's (stage 2 keeps SAVi's: 2 epochs of 2 minibatches at 2.5e-4)
minibatches: 4
lr: 0.0005
curriculum:             # stage 1's: [until this fraction of its frames, starts within this many metres]
  - [0.25, 6.0]
  - [0.5, 10.0]
num_envs: 16
memory_size: 8          # stage 2's scene memory, the quickstart's (the paper: 150)
max_steps: 500
checkpoint_every: 5
device: cpu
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
splits: [SH/HS, SH/US, UH/HS, UH/US]
num_episodes: 100
eval_envs: 32

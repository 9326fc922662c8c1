# Stage 2 at the paper's sizes (memory 150, SAVi's d_model 256 / 8 heads, ResNet encoders), for GPU machines.
out_dir: ksaven_runs/stage2_paper
stage1_checkpoint: ksaven_runs/stage1_paper/last.pt
memory_size: 150
num_envs: 16
model:
  d_model: 256
  heads: 8
  vision_kind: resnet
  audio_kind: resnet
ppo:
  total_frames: 200000000
  frames_per_batch: 2400   # 150 steps x 16 envs
  epochs: 2                # SAVi's PPO (the small config trains 4 x 4 minibatches at 5e-4 instead)
  minibatches: 2
  lr: 0.00025
  curriculum: []           # the paper's starts throughout
  checkpoint_every: 50
  eval_every: 50
  eval_episodes: 200
  device: cuda             # the network on the GPU (under torchrun, each rank its own); the env steps on the CPU

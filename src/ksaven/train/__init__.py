"""Training the policies: TorchRL modules around the actor-critic, PPO with auxiliary losses, the two stages."""

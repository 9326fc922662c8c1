"""TensorDict transforms that other navigation projects can reuse; none imports ``ksaven.envs``."""

from ksaven.transforms.graph_embedding import GraphEmbedding

__all__ = ["GraphEmbedding"]

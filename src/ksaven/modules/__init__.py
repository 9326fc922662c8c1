"""Networks: the Graph Encoder Networks now; encoders, the location predictor, the SMT and the
actor-critic heads come with the agents."""

from ksaven.modules.gen import GraphEncoderNetwork

__all__ = ["GraphEncoderNetwork"]

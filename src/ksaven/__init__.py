"""K-SAVEN on TorchRL: semantic audio-visual navigation with knowledge-driven scene priors.

Importing ``ksaven`` registers the gymnasium environment ``ksaven/SemanticAudioNav-v0``; everything else
is imported from its subpackage (``ksaven.world``, ``ksaven.envs``, ``ksaven.evaluate``, ...).
"""

__version__ = "0.1.0"


def _register_gymnasium() -> None:
    import gymnasium

    gym_id = "ksaven/SemanticAudioNav-v0"
    if gym_id not in gymnasium.registry:
        gymnasium.register(id=gym_id, entry_point="ksaven.envs.gym_env:SemanticAudioNavGymEnv")


_register_gymnasium()

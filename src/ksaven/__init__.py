"""K-SAVEN on TorchRL: semantic audio-visual navigation with knowledge-driven scene priors.

Importing ``ksaven`` registers the gymnasium environment ``ksaven/SemanticAudioNav-v0``; everything else
is imported from its subpackage (``ksaven.world``, ``ksaven.envs``, ``ksaven.evaluate``, ...).
"""

import multiprocessing

import gymnasium

__version__ = "0.1.0"


def _make_gym_env(**kwargs):
    """The registered entry point: ``SemanticAudioNavGymEnv(**kwargs)``, imported without changing the
    process's multiprocessing start method. The env is imported here, when ``gymnasium.make`` builds one,
    because its package imports torch and torchrl, which ``import ksaven`` is kept free of; and torchrl's import
    sets ``spawn`` for the whole process when none was set, so this puts back what the user had."""
    before = multiprocessing.get_start_method(allow_none=True)
    try:
        from ksaven.envs.gym_env import SemanticAudioNavGymEnv
    finally:
        if multiprocessing.get_start_method(allow_none=True) != before:
            multiprocessing.set_start_method(before, force=True)
    return SemanticAudioNavGymEnv(**kwargs)


def _register_gymnasium() -> None:
    gym_id = "ksaven/SemanticAudioNav-v0"
    if gym_id not in gymnasium.registry:
        # max_episode_steps is ksaven.world.episodes.MAX_STEPS, spelled here to keep `import ksaven` light
        gymnasium.register(id=gym_id, entry_point="ksaven:_make_gym_env", max_episode_steps=500)


_register_gymnasium()

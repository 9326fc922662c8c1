"""TensorDict transforms that other navigation projects can reuse; none imports ``ksaven.envs``."""

from ksaven.transforms.belief import ScoreBelief
from ksaven.transforms.classifier import ClassifierScores, FrozenClassifier
from ksaven.transforms.crop import AreaResize, CentreCrop
from ksaven.transforms.graph_embedding import GraphEmbedding
from ksaven.transforms.held_sound import HoldLastSound
from ksaven.transforms.mute import MuteAudio
from ksaven.transforms.spectrogram import BinauralSpectrogram

__all__ = [
    "AreaResize",
    "BinauralSpectrogram",
    "CentreCrop",
    "ClassifierScores",
    "FrozenClassifier",
    "GraphEmbedding",
    "HoldLastSound",
    "MuteAudio",
    "ScoreBelief",
]

"""Evaluation: reference agents, the batched evaluator, per-episode results and the paper's tables."""

from ksaven.evaluate.agents import OracleAgent, RandomWalkAgent, make_agent
from ksaven.evaluate.evaluator import EpisodeResult, evaluate, read_results
from ksaven.evaluate.tables import format_table, summarize

__all__ = [
    "EpisodeResult",
    "OracleAgent",
    "RandomWalkAgent",
    "evaluate",
    "format_table",
    "make_agent",
    "read_results",
    "summarize",
]

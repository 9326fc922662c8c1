"""Evaluation: reference and trained agents, the batched evaluator, per-episode results, bootstrap intervals and
the paper's tables."""

from ksaven.evaluate.agents import OracleAgent, RandomWalkAgent, make_agent
from ksaven.evaluate.evaluator import EpisodeResult, evaluate, read_results
from ksaven.evaluate.stats import Interval, mean_interval, paired_difference
from ksaven.evaluate.tables import format_table, summarize

__all__ = [
    "EpisodeResult",
    "Interval",
    "OracleAgent",
    "RandomWalkAgent",
    "evaluate",
    "format_table",
    "make_agent",
    "mean_interval",
    "paired_difference",
    "read_results",
    "summarize",
]

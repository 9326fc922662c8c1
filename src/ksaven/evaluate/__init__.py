"""Evaluation: reference and trained agents, the batched evaluator, per-episode results, bootstrap intervals (over
episodes and over agent seeds), paired comparisons, the paper's tables and where episodes fail."""

from ksaven.evaluate.agents import OracleAgent, RandomWalkAgent, make_agent
from ksaven.evaluate.evaluator import EpisodeResult, evaluate, read_results
from ksaven.evaluate.failures import classify_failure, format_failures, summarize_failures
from ksaven.evaluate.stats import Interval, mean_interval, mean_interval_over_seeds, paired_difference
from ksaven.evaluate.tables import compare, format_table, summarize, summarize_seeds

__all__ = [
    "EpisodeResult",
    "Interval",
    "OracleAgent",
    "RandomWalkAgent",
    "classify_failure",
    "compare",
    "evaluate",
    "format_failures",
    "format_table",
    "make_agent",
    "mean_interval",
    "mean_interval_over_seeds",
    "paired_difference",
    "read_results",
    "summarize",
    "summarize_failures",
    "summarize_seeds",
]

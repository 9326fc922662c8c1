"""How well the builder recovers the paper's graph from ksaven houses, as objects stray from the priors.

For each against-prior share, generates houses, counts region-object co-occurrences, builds the graph
and prints its edge precision and recall against the paper's graph (344 edges).

    python benchmarks/kg_recovery.py [--houses 300] [--shares 0 0.05 0.1 0.2 0.3] [--seed 0]
"""

from __future__ import annotations

import argparse

from ksaven.kg import KnowledgeGraph, edge_precision_recall
from ksaven.kg.builder import build_graph, counts_from_houses
from ksaven.world import World


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--houses", type=int, nargs="+", default=[68, 300])
    parser.add_argument("--shares", type=float, nargs="+", default=[0.0, 0.05, 0.1, 0.2, 0.3])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    paper = KnowledgeGraph.from_tables()
    print(f"{'against-prior share':>20}{'houses':>8}{'edges':>7}{'precision':>11}{'recall':>8}{'τ':>7}")
    for share in args.shares:
        houses = World(args.seed, max(args.houses), against_prior_share=share, cache_dir=None).build(progress=False)
        for n in args.houses:
            built = build_graph(counts_from_houses(houses[:n]))
            precision, recall = edge_precision_recall(built.graph, paper)
            print(
                f"{share:>20.2f}{n:>8}{built.graph.num_edges:>7}{precision:>11.3f}{recall:>8.3f}{built.object_threshold:>7.3f}"
            )


if __name__ == "__main__":
    main()

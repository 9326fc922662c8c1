"""Graph Encoder Network forward + backward passes per second at batch 256, on one CPU thread (and on
the GPU when there is one).

    python benchmarks/gen_throughput.py [--batch 256] [--iters 200]
"""

from __future__ import annotations

import argparse
import time

import torch

from ksaven.kg import KnowledgeGraph
from ksaven.kg.embeddings import load_node_embeddings
from ksaven.modules.gen import GraphEncoderNetwork


def rate(gen: GraphEncoderNetwork, scores: torch.Tensor, iters: int) -> float:
    for _ in range(10):
        gen(scores)[1].sum().backward()
    if scores.is_cuda:
        torch.cuda.synchronize()
    start = time.perf_counter()
    for _ in range(iters):
        gen.zero_grad(set_to_none=True)
        gen(scores)[1].square().sum().backward()
    if scores.is_cuda:
        torch.cuda.synchronize()
    return iters / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--iters", type=int, default=200)
    args = parser.parse_args()
    torch.set_num_threads(1)
    graph, embeddings = KnowledgeGraph.from_tables(), load_node_embeddings()
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    print(f"{'GEN':<10}{'device':<8}{'batch':>6}{'fwd+bwd/s':>12}{'samples/s':>12}")
    for scored, width in (("all", 45), ("objects", 21)):
        for device in devices:
            gen = GraphEncoderNetwork.from_graph(graph, embeddings, scored=scored).to(device)
            r = rate(gen, torch.rand(args.batch, width, device=device), args.iters)
            name = "GEN^v" if scored == "all" else "GEN^b"
            print(f"{name:<10}{device:<8}{args.batch:>6}{r:>12,.0f}{r * args.batch:>12,.0f}")


if __name__ == "__main__":
    main()

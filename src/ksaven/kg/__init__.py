"""The knowledge graph: the paper's scene prior, a builder from co-occurrence counts, ConceptNet-style
triples, node embeddings and plots."""

from ksaven.kg.embeddings import NodeEmbeddings, load_glove, load_node_embeddings, vertex_text
from ksaven.kg.graph import KnowledgeGraph, edge_precision_recall, normalize_adjacency

__all__ = [
    "KnowledgeGraph",
    "NodeEmbeddings",
    "edge_precision_recall",
    "load_glove",
    "load_node_embeddings",
    "normalize_adjacency",
    "vertex_text",
]

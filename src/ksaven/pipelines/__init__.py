"""What the two long pipelines, ``ksaven quickstart`` (:mod:`ksaven.quickstart`) and the experiment grid
(:mod:`ksaven.experiments`), share: the recipe configs of a world's classifiers and of a variant's stages
(:mod:`ksaven.pipelines.configs`), and the loop that trains them, each step only when its output is not there yet
(:mod:`ksaven.pipelines.runner`). The quickstart is one cell of such a grid, laid out under one folder.
"""

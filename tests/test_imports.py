"""No import cycle between the modules of ``src/ksaven``, counting imports inside functions too (a cycle hidden
in a function is still a cycle: the two modules cannot be understood, or moved, one without the other); and no
import inside a function whose docstring, or whose module's, does not say why it waits there."""

import ast
import re
from pathlib import Path

import ksaven

SRC = Path(ksaven.__file__).parent


def module_name(path: Path, src: Path) -> str:
    parts = list(path.relative_to(src.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(src: Path = SRC) -> dict[str, set[str]]:
    """``{module: the ksaven modules it imports}``; ``from a import b`` counts as importing ``a.b`` when that is a
    module, else ``a``; a package's ``__init__`` is the package."""
    modules = {module_name(p, src): p for p in src.rglob("*.py")}
    graph = {m: set() for m in modules}
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [
                    f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module
                    for a in node.names
                ]
            else:
                continue
            for target in targets:
                while target not in modules and "." in target:
                    target = target.rsplit(".", 1)[0]
                if target in modules and target != name:
                    graph[name].add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iteratively)."""
    index, low, on_stack, stack, out, counter = {}, {}, set(), [], [], 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    out.append(sorted(component))
    return out


def test_no_module_of_the_package_imports_itself_through_others():
    found = cycles(import_graph())
    assert not found, "import cycles (move what both need into a module of its own): " + "; ".join(
        " <-> ".join(c) for c in found
    )


def test_the_cycle_finder_finds_a_cycle_and_only_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set(), "c": {"a", "b"}}) == []


def test_imports_inside_functions_count(tmp_path):
    package = tmp_path / "ksaven"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "one.py").write_text("from ksaven.two import f\n")
    (package / "two.py").write_text("def f():\n    from ksaven import one\n")
    assert cycles(import_graph(package)) == [["ksaven.one", "ksaven.two"]]


#: A sentence explains why imports wait for their function when it speaks of importing (import, imports,
#: imported, importing) and gives a reason with one of these words: "torch is imported only when ...", "...
#: imports matplotlib inside, so that ...", "... because its import prints ...", "... without torch", "kept light
#: for ``ksaven --help``".
IMPORT_WORD = re.compile(r"\bimport(s|ed|ing)?\b", re.IGNORECASE)
REASON_WORD = re.compile(
    r"\b(because|so that|only (when|where|if|in|inside)|without|keep(s|ing)?|kept)\b", re.IGNORECASE
)


def sentences(docstring: str) -> list[str]:
    """The docstring's sentences, each on one line (a sentence ends at ``.``, ``!`` or ``?`` before a capital,
    a backquote or a blank line); doctest lines (``>>>``, ``...``) are code, not sentences, and left out."""
    prose = "\n".join(line for line in docstring.splitlines() if not line.lstrip().startswith((">>>", "...")))
    paragraphs = re.split(r"\n\s*\n", prose)
    return [s for p in paragraphs for s in re.split(r"(?<=[.!?])\s+(?=[A-Z`(])", " ".join(p.split()))]


def explains_deferred_imports(docstring: str | None) -> bool:
    return any(IMPORT_WORD.search(s) and REASON_WORD.search(s) for s in sentences(docstring or ""))


def unexplained_function_imports(src: Path = SRC) -> list[str]:
    """``file:line function(): the import``, for each import statement inside a function where neither that
    function's docstring, an enclosing function's or class's, nor the module's explains the wait
    (:func:`explains_deferred_imports`)."""
    found = []

    def visit(node, path: Path, names: list[str], in_function: bool, explained: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                inner = explained or explains_deferred_imports(ast.get_docstring(child))
                function = in_function or not isinstance(child, ast.ClassDef)
                visit(child, path, [*names, child.name], function, inner)
                continue
            if isinstance(child, ast.Import | ast.ImportFrom) and in_function and not explained:
                found.append(f"{path.relative_to(src.parent)}:{child.lineno} {'.'.join(names)}(): {ast.unparse(child)}")
            visit(child, path, names, in_function, explained)

    for path in sorted(src.rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        visit(tree, path, [], False, explains_deferred_imports(ast.get_docstring(tree)))
    return found


def test_every_import_inside_a_function_says_why_it_is_there():
    found = unexplained_function_imports()
    assert not found, (
        f"{len(found)} imports inside functions with no reason given. Move each to the top of its module (if that "
        "makes an import cycle, test_no_module_of_the_package_imports_itself_through_others names it: move what "
        "both modules need into the lower one, do not hide the cycle in a function); or, where it must wait for its function (an optional dependency; torch, "
        "torchrl, matplotlib or pybullet kept off a path that does not need them), say why in one sentence of the "
        "function's docstring, or of the module's when all its functions wait for the same reason, that speaks of "
        "importing and gives the reason (with 'because', 'so that', 'only when', 'without', 'keep...'): "
        '"matplotlib is imported only when a figure is drawn".\n' + "\n".join(found)
    )


def test_an_unexplained_import_inside_a_function_is_found(tmp_path):
    package = tmp_path / "ksaven"
    package.mkdir()
    (package / "__init__.py").write_text('"""Imports the world."""\n')
    (package / "bare.py").write_text(
        "import os\n\n\ndef f():\n    import json\n\n\nclass C:\n    def m(self):\n        if True:\n"
        "            from ksaven import bare\n"
    )
    (package / "told.py").write_text(
        '"""Some words.\n\nThe functions import torch only when they run, so that this module stays light."""\n\n\n'
        "def f():\n    import torch\n"
    )
    (package / "own.py").write_text(
        'def f():\n    """One.\n\n    matplotlib is imported here because a figure needs it."""\n    import matplotlib\n\n\n'
        'class C:\n    """pybullet is imported in the methods, without which it prints a line."""\n\n'
        "    def m(self):\n        import pybullet\n"
    )
    (package / "vague.py").write_text(
        '"""Importing this registers nothing.\n\nThe functions are short.\n\n    >>> import json  # kept off\n"""\n'
        "\n\ndef f():\n    import json\n"
    )
    assert unexplained_function_imports(package) == [
        "ksaven/bare.py:5 f(): import json",
        "ksaven/bare.py:11 C.m(): from ksaven import bare",
        "ksaven/vague.py:10 f(): import json",
    ]

"""TorchRL's ``in_keys`` / ``out_keys`` for every ksaven transform, with ``in_key=`` / ``out_key=`` as aliases.

TorchRL transforms take key lists; ksaven's first took single keys. :func:`key_list` reads either spelling,
checks the count each transform needs and names the transform and the argument when it is wrong.
"""

from __future__ import annotations

from collections.abc import Sequence

from tensordict.utils import NestedKey


def as_key_list(value: NestedKey | Sequence[NestedKey]) -> list[NestedKey]:
    # A str or a tuple of str is one (possibly nested) key, as in TorchRL; anything else is a list of keys.
    if isinstance(value, str) or (isinstance(value, tuple) and all(isinstance(v, str) for v in value)):
        return [value]
    return list(value)


def key_list(
    owner: str,
    name: str,
    keys: NestedKey | Sequence[NestedKey] | None,
    aliases: Sequence[NestedKey | None],
    default: Sequence[NestedKey] | None,
) -> list[NestedKey]:
    """The keys for argument ``name`` of transform ``owner``: ``keys`` if given, else ``aliases`` (the single-key
    arguments, ``None`` where not given) filled in from ``default``; exactly ``len(aliases)`` keys.

    Examples:
        >>> key_list("T", "in_keys", None, [None, "b"], ["x", "y"])
        ['x', 'b']
        >>> key_list("T", "in_keys", ("obs", "audio"), [None], ["audio"])
        [('obs', 'audio')]
    """
    count = len(aliases)
    if keys is not None:
        if any(alias is not None for alias in aliases):
            raise TypeError(f"{owner}: pass {name}= or the single-key arguments, not both")
        out = as_key_list(keys)
        if len(out) != count:
            raise ValueError(f"{owner}: {name} needs {count} key(s), got {len(out)}: {out}")
        return out
    if default is None and any(alias is None for alias in aliases):
        raise TypeError(f"{owner}: {name}= is required (the {count} key(s) it reads or writes)")
    return [alias if alias is not None else default[i] for i, alias in enumerate(aliases)]


def in_place_keys(
    owner: str, in_keys: NestedKey | Sequence[NestedKey], out_keys: NestedKey | Sequence[NestedKey] | None
) -> tuple[list[NestedKey], list[NestedKey]]:
    """``(in_keys, out_keys)`` for a transform that maps each key on its own: ``out_keys`` default to
    ``in_keys`` (in place) and must match them in number.

    Examples:
        >>> in_place_keys("T", "rgb", None)
        (['rgb'], ['rgb'])
    """
    ins = as_key_list(in_keys)
    outs = ins if out_keys is None else as_key_list(out_keys)
    if not ins or len(outs) != len(ins):
        raise ValueError(f"{owner}: in_keys {ins} and out_keys {outs} must be non-empty and match in number")
    return ins, list(outs)

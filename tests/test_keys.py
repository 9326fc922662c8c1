"""Every TensorDict key is spelled in ksaven/keys.py and nowhere else in the package."""

import ast
from pathlib import Path

import ksaven
from ksaven import keys

SRC = Path(ksaven.__file__).parent
KEY_VALUES = {v for k, v in vars(keys).items() if k.isupper() and isinstance(v, str)} - {keys.METRICS}
#: Files whose strings may coincide with a key without being one: SoundSpaces' episode-file and observation-file
#: field names and the CLI's ``pretrain audio|vision`` sub-command names.
NOT_KEYS = {
    ("world/episodes.py", "episode_id"),
    ("cli.py", "audio"),
    ("soundspaces/episodes.py", "episode_id"),
    ("soundspaces/fixture.py", "episode_id"),
    ("soundspaces/fixture.py", "rgb"),
    ("soundspaces/fixture.py", "depth"),
    ("soundspaces/observations.py", "rgb"),
    ("soundspaces/observations.py", "depth"),
}


def test_no_key_is_spelled_outside_keys_py():
    offenders = []
    for path in SRC.rglob("*.py"):
        if path.name == "keys.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            rel = path.relative_to(SRC).as_posix()
            if isinstance(node, ast.Constant) and node.value in KEY_VALUES and (rel, node.value) not in NOT_KEYS:
                offenders.append(f"{rel}:{node.lineno} {node.value!r}")
    assert not offenders, offenders


def test_privileged_keys_are_keys():
    assert set(keys.PRIVILEGED) <= KEY_VALUES

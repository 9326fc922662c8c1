"""A SoundSpaces-format root written once per session (``ksaven.soundspaces.fixture``), and its world."""

import pytest

from ksaven.soundspaces import SoundSpacesWorld, write_fixture


@pytest.fixture(scope="session")
def ss_root(tmp_path_factory):
    return write_fixture(tmp_path_factory.mktemp("soundspaces"))


@pytest.fixture(scope="session")
def ss_world(ss_root):
    return SoundSpacesWorld(ss_root)


@pytest.fixture
def fresh_root(tmp_path):
    """A root of its own, for tests that damage it."""
    return write_fixture(tmp_path)

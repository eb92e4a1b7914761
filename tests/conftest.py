import copy

import pytest

from laeutils import params as P
from tests.smoke import DvcSmoke, SmokeChain


@pytest.fixture(scope="session")
def smoke_params():
    return P.resolve_profile("smoke")


@pytest.fixture
def params(smoke_params):
    """A fresh, mutable copy of the smoke profile."""
    return copy.deepcopy(smoke_params)


@pytest.fixture(scope="session")
def smoke(tmp_path_factory):
    """The smoke pipeline in a temporary workspace; `smoke.run_through(stem)` runs the chain up to a notebook."""
    return SmokeChain(tmp_path_factory.mktemp("smoke_pipeline"))


@pytest.fixture(scope="session")
def smoke_dvc(tmp_path_factory):
    """The smoke pipeline built by `dvc repro` in a fresh git copy of the project (tests/smoke.py: DvcSmoke)."""
    return DvcSmoke(tmp_path_factory.mktemp("smoke_dvc"))

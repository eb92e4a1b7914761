import copy

import pytest

from laeutils import params as P


@pytest.fixture(scope="session")
def smoke_params():
    return P.resolve_profile("smoke")


@pytest.fixture
def params(smoke_params):
    """A fresh, mutable copy of the smoke profile."""
    return copy.deepcopy(smoke_params)

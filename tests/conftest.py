import copy
import json
import os
from pathlib import Path

import pytest

from laeutils.core import params as P
from laeutils.pipeline import runtime
from tests.smoke import THREADS, DvcSmoke, SmokeChain

# The suite, its kernels and its subprocesses on one thread each: the DVC smoke build runs beside them on the
# other core (tests/smoke.py).
os.environ.update(THREADS)
runtime.configure(1)


@pytest.fixture(scope="session")
def smoke_params():
    return P.resolve_profile("smoke")


@pytest.fixture
def project(tmp_path, monkeypatch):
    """A project root (dvc.yaml) as cwd, its pipeline folder data/, shipping on (laeutils.core.shipped)."""
    (tmp_path / "dvc.yaml").write_text("stages: {}\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("LAE_SHIPPED", "1")
    return tmp_path


@pytest.fixture
def params(smoke_params):
    """A fresh, mutable copy of the smoke profile."""
    return copy.deepcopy(smoke_params)


@pytest.fixture(scope="session")
def smoke(tmp_path_factory):
    """The smoke pipeline in a temporary workspace; `smoke.run_through(stem)` runs the chain up to a notebook."""
    return SmokeChain(tmp_path_factory.mktemp("smoke_pipeline"))


def pytest_collection_modifyitems(items):
    """The tests that wait for the DVC smoke build (fixture `smoke_dvc`) go last, in their order: the build and
    its experiments run in the background meanwhile, so the suite waits for them as late as it can."""
    items.sort(key=lambda item: "smoke_dvc" in item.fixturenames)  # stable: the order within each part is kept


@pytest.fixture(scope="session", autouse=True)
def _smoke_dvc_build(request, tmp_path_factory):
    """Starts the DVC smoke build with the session when a collected test asks for `smoke_dvc`: it runs beside the
    rest of the suite (one thread each), so `make test` waits for one smoke build, not two in a row. When the
    scale-out experiments are asked for (fixture `smoke_dvc_experiments`), they follow the build in the same
    background thread."""
    items = request.session.items
    if any("smoke_dvc" in item.fixturenames for item in items):
        experiments = any("smoke_dvc_experiments" in item.fixturenames for item in items)
        build = DvcSmoke(tmp_path_factory.mktemp("smoke_dvc"), experiments=experiments)
        yield build
        if os.environ.get("LAE_SUITE_TIMINGS"):  # benchmarks/test_suite.py: when the background work ended
            Path(os.environ["LAE_SUITE_TIMINGS"]).write_text(json.dumps(build.seconds))
        return
    yield None


@pytest.fixture(scope="session")
def smoke_dvc(_smoke_dvc_build):
    """The smoke pipeline built by `dvc repro` in a fresh git copy of the project (tests/smoke.py: DvcSmoke)."""
    return _smoke_dvc_build.ready()


@pytest.fixture(scope="session")
def smoke_dvc_experiments(smoke_dvc):
    """`dvc queue status` after the scale-out experiments that the build's thread queued and ran
    (tests/smoke.py: run_seed_experiments)."""
    return smoke_dvc.experiments_ready()

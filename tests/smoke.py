"""The smoke-profile notebook chain the notebook tests share (fixture `smoke` in conftest.py), and the smoke
pipeline built by `dvc repro` in a copy of the project (fixture `smoke_dvc`, tests/test_scaleout.py)."""
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import papermill as pm

from laeutils.core.params import resolve_profile
from laeutils.core.paths import project_root

ROOT = project_root(Path(__file__).parent)
NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
PER_RUN = "07_planner_training"  # run once per entry of planner_runs
# Every smoke build runs on one thread (conftest.py puts these in the suite's environment, which the kernels and
# subprocesses inherit): the papermill chain and the DVC build run side by side on the two cores (fixture
# smoke_dvc), and `dvc queue start -j 2` runs two 1-thread experiments (more threads than cores spin).
THREADS = {"LAE_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


class SmokeChain:
    """Runs the notebooks in order into one workspace, each at most once."""

    def __init__(self, workspace: Path):
        self.workspace, self.done = workspace, []

    @property
    def results(self) -> Path:
        return self.workspace / "results"

    def run_through(self, stem: str) -> Path:
        for nb in NOTEBOOKS:
            if nb.stem not in self.done:
                if nb.stem == PER_RUN:  # one training run per entry of planner_runs, as the DVC foreach stage
                    for run in resolve_profile("smoke")["planner_runs"]:
                        run_notebook(nb, self.workspace, out_name=f"{nb.stem}_{run}.ipynb", run=run)
                else:
                    run_notebook(nb, self.workspace)
                self.done.append(nb.stem)
            if nb.stem == stem:
                return self.workspace / nb.name
        raise KeyError(stem)


def run_notebook(nb: Path, workspace: Path, out_name: str | None = None, **parameters):
    pm.execute_notebook(str(nb), str(workspace / (out_name or nb.name)), kernel_name="python3", cwd=str(ROOT),
                        parameters={"profile": "smoke", "out_dir": str(workspace / "results"),
                                    "data_dir": str(workspace / "data"), **parameters},
                        progress_bar=False)


BIN = Path(sys.executable).parent


def sh(cmd, cwd, timeout=1800) -> str:
    """Run `cmd` (a shell string or an argv list) in `cwd` with the test's environment on PATH; its stdout.
    A failure shows the tail of both streams."""
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}", "DVC_NO_ANALYTICS": "1",
           "DVC_NO_UPDATER": "1", **THREADS}
    res = subprocess.run(cmd, cwd=cwd, env=env, shell=isinstance(cmd, str), capture_output=True, text=True,
                         timeout=timeout)
    assert res.returncode == 0, f"{cmd} failed:\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
    return res.stdout


def project_copy(dest: Path, skip: tuple[str, ...] = ()) -> Path:
    """The working tree's files (tracked and untracked, not ignored) in a fresh git repository, less those under
    the folders `skip` (e.g. "results/": the pipeline writes it, and the committed cpu outputs would stay behind)."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT, capture_output=True,
                           text=True, check=True).stdout.split("\0")
    for f in filter(None, files):
        if (ROOT / f).is_file() and not f.startswith(skip):
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, dest / f)
    return dest


class DvcSmoke:
    """A copy of the project (`repo`, without the committed results/) whose params.yaml is the smoke profile,
    built by `dvc repro` and committed. `results` is a copy of its results/ taken right after the build (tests
    may go on to run experiments in `repo`, which change its workspace).

    The build runs in a background thread from construction on (`dvc repro` is a subprocess, so it takes the
    second core while the suite goes on in the first); `ready()` waits for it and re-raises its failure.
    With `experiments=True` the same thread then queues and runs the scale-out experiments
    (`run_seed_experiments`) while the suite goes on; `experiments_ready()` waits for them."""

    def __init__(self, root: Path, experiments: bool = False):
        self.root, self.repo, self.results = root, root / "repo", root / "results_after_repro"
        self.experiments = experiments
        self.seconds: dict[str, float] = {}  # build_s, experiments_done_s: from construction (benchmarks/test_suite.py)
        self._built = threading.Event()
        self._error: BaseException | None = None
        self._exp_error: BaseException | None = None
        self._thread = threading.Thread(target=self._build, name="smoke_dvc build", daemon=True)
        self._thread.start()

    def _build(self) -> None:
        t0 = time.perf_counter()
        try:
            project_copy(self.repo, skip=("results/",))
            sh("git init -q && git config user.name test && git config user.email test@example.invalid && "
               f"{sys.executable} -m laeutils.core.params use smoke --out params.yaml && git add -A && git commit -qm copy",
               self.repo)
            # as `make repro` runs it (one worker: the suite has the other core), then the studies
            sh(f"{sys.executable} -m laeutils.pipeline.pool repro --jobs 1 && dvc repro --quiet", self.repo, timeout=2400)
            sh("git add -A && git commit -qm 'smoke pipeline'", self.repo)
            shutil.copytree(self.repo / "results", self.results)
        except BaseException as e:  # noqa: BLE001 (handed to the test that waits for the build)
            self._error = e
        finally:
            self.seconds["build_s"] = round(time.perf_counter() - t0, 1)
            self._built.set()
        if self.experiments and self._error is None:
            try:
                run_seed_experiments(self.repo)
            except BaseException as e:  # noqa: BLE001 (handed to the test that waits for the experiments)
                self._exp_error = e
            self.seconds["experiments_done_s"] = round(time.perf_counter() - t0, 1)

    def ready(self) -> "DvcSmoke":
        self._built.wait()
        if self._error is not None:
            raise RuntimeError(f"the DVC smoke build failed: {self._error}") from self._error
        return self

    def experiments_ready(self) -> str:
        """Waits for the experiments; `dvc queue status` after them."""
        if not self.experiments:
            raise RuntimeError("this DvcSmoke was built without experiments=True")
        self.ready()
        self._thread.join()
        if self._exp_error is not None:
            raise RuntimeError(f"the queued experiments failed: {self._exp_error}") from self._exp_error
        return sh("dvc queue status", self.repo)


SEED_EXPERIMENTS = ("madp-u1-s0", "madp-sp4-s0")  # seed 1 of each, queued and run two at a time (test_scaleout)


def run_seed_experiments(repo: Path, timeout: float = 1800) -> None:
    """Queues seed 1 of SEED_EXPERIMENTS (`python -m laeutils.pipeline.queue`), each reproducing up to the ablations
    stage, and runs them with `dvc queue start -j 2` (two 1-thread experiments on the two cores), until none
    is queued or running."""
    sh(f"{sys.executable} -m laeutils.pipeline.queue --seeds 1 --runs {' '.join(SEED_EXPERIMENTS)} --stage ablations", repo)
    sh("dvc queue start -j 2", repo)
    deadline = time.time() + timeout
    while time.time() < deadline:
        status = sh("dvc queue status", repo)
        if "Queued" not in status and "Running" not in status:
            return
        time.sleep(5)
    raise TimeoutError(f"the queued experiments did not finish in {timeout:.0f} s:\n{status}")

# Obvious targets for a reproducible run on 2 CPU cores. `make help` lists them.
PY      ?= $(shell command -v python3.11 || command -v python3)
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
PROFILE ?= cpu
JOBS    ?= 2

# Thread counts are explicit everywhere (the notebooks set them again from params.yaml).
export OMP_NUM_THREADS ?= 2
export MKL_NUM_THREADS ?= 2
export OPENBLAS_NUM_THREADS ?= 2
# OpenMP threads sleep while they wait for a core, instead of spinning: a 2-thread stage beside one busy 1-thread
# neighbour took 2.6x its alone-time per step by default and 1.4x with PASSIVE, no slower alone
# (benchmarks/thread_neighbour.py, results/benchmarks/thread_neighbour.json).
export OMP_WAIT_POLICY ?= PASSIVE
# No network at run time: DVC analytics and update checks off.
export DVC_NO_ANALYTICS := 1
export DVC_NO_UPDATER := 1
export PYTHONUNBUFFERED := 1
export PATH := $(abspath $(BIN)):$(PATH)

.PHONY: help env repro repro-scratch studies html plots metrics exp dag test verify lab profile status bench bench-queue bench-training bench-tests bench-fresh clean-env

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed 's/:.*## /\t/' | awk -F'\t' '{printf "  %-15s %s\n", $$1, $$2}'

$(STAMP): environment.lock pyproject.toml laeutils/pipeline/kernel.py
	@$(PY) -c 'import sys; assert sys.version_info[:2] == (3, 11), f"Python 3.11 is required, found {sys.version}"'
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r environment.lock
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	$(BIN)/python -m ipykernel install --sys-prefix --name laeutils --display-name "Python (laeutils)" >/dev/null
	$(BIN)/python -m laeutils.pipeline.kernel >/dev/null
	touch $(STAMP)

env: $(STAMP)  ## build .venv from environment.lock (once; again when the lock or the kernel changes)

repro: env  ## the whole pipeline, profile of params.yaml (cpu by default), reusing the shipped checkpoints
	$(BIN)/python -m laeutils.pipeline.pool repro --jobs $(JOBS)

repro-scratch: env  ## the same, retraining everything (data/ moved to data.previous/, nothing shipped read)
	rm -rf data.previous
	if [ -d data ]; then mv data data.previous; fi
	LAE_SHIPPED=0 $(MAKE) repro

studies: env  ## the studies beyond the paper, notebooks 09, 11, 12 (minutes when shipped, hours from scratch)
	$(BIN)/dvc repro dataset
	$(BIN)/python -m laeutils.pipeline.pool scaling --jobs $(JOBS)
	$(BIN)/dvc repro recmae_scaling training_seeds
	$(BIN)/dvc repro planning_reconstructor
	$(BIN)/python -m laeutils.pipeline.pool settings --jobs $(JOBS)
	$(BIN)/dvc repro planning_settings
	$(BIN)/dvc repro --force --single-item summary
	$(BIN)/python -m laeutils.reporting.summary --times

test: env  ## ruff, then pytest: every notebook end to end under papermill in the smoke profile
	$(BIN)/ruff check laeutils tests benchmarks studies
	$(BIN)/python -m pytest

verify: env  ## make repro, then compare every metric with the committed one (within stated tolerances)
	$(MAKE) repro
	$(BIN)/python -m laeutils.pipeline.verify

lab: env  ## JupyterLab at the project root (kernel "Python (laeutils)"; runs by hand write to scratch/)
	$(BIN)/jupyter lab --ip 127.0.0.1 --no-browser --allow-root --notebook-dir .

profile: env  ## switch params.yaml to PROFILE=smoke|cpu|paper; then `make repro`
	$(BIN)/python -m laeutils.core.params use $(PROFILE)

status: env  ## what is stale, and the headline tables (the rest: results/summary.md)
	@$(BIN)/python -m laeutils.pipeline.status --headline

EXP_COLUMNS := Experiment|Created|^table_II\.recmae\.|^fig_ex2_1\.(madp|cnn_attention|cnn|random)$$

plots: env  ## dvc plots show as PNG files, offline (results/plots/index.md; not committed)
	$(BIN)/python -m laeutils.pipeline.dvc_plots

html: env  ## the executed notebooks as HTML with offline math (results/html/index.html; not committed)
	$(BIN)/python -m laeutils.pipeline.html

metrics: env  ## the headline metrics one per line (REV=HEAD~1: beside their committed values there)
	@$(BIN)/python -m laeutils.pipeline.status --metrics $(if $(REV),--diff $(REV))

exp: env  ## dvc exp show: Table II's RecMAE and Fig. ex2_1's planners (the rest: dvc metrics show)
	$(BIN)/dvc exp show --no-pager --md --drop '.*' --keep '$(EXP_COLUMNS)'

dag: env  ## the pipeline as a Mermaid flowchart (dvc dag --mermaid)
	$(BIN)/dvc dag --mermaid

bench: env  ## time reconstruction and planning (after make repro) into results/benchmarks/
	$(BIN)/python benchmarks/reconstruction.py
	$(BIN)/python benchmarks/env_throughput.py
	$(BIN)/python benchmarks/madp_throughput.py
	$(BIN)/python benchmarks/planner_training.py
	$(BIN)/python benchmarks/ablation_queue.py --sequential-only
	$(BIN)/python benchmarks/reconstruction_training.py
	$(BIN)/python benchmarks/planning_speed.py
	$(BIN)/python benchmarks/thread_neighbour.py

bench-training: env  ## RecMAE / AE training levers (bf16, batch, threads, compile), test MSE too (~25 min)
	$(BIN)/python benchmarks/reconstruction_training.py --accuracy

bench-queue: env  ## the ablation's runs as queued DVC experiments, 2 at a time (~30 min)
	$(BIN)/python benchmarks/ablation_queue.py --jobs 2 --seed 1

bench-tests: env  ## time make test per test file (results/benchmarks/test_suite.json; quiet machine)
	$(BIN)/python benchmarks/test_suite.py

bench-fresh: env  ## make repro on a fresh clone of HEAD, timed per stage (results/benchmarks/fresh_repro.json; ~20 min)
	$(BIN)/python benchmarks/fresh_repro.py

clean-env:  ## remove .venv
	rm -rf $(VENV)

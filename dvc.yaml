# The pipeline: each stage executes one notebook with papermill (parameters from params.yaml),
# writes its executed copy, figures and tables to results/ (committed, cache: false) and its
# data to data/ (DVC-cached, git-ignored). `dvc repro` reruns exactly the stages whose
# notebook, code, parameters or inputs changed; `dvc dag` draws the flow.
vars:
  - nb: mkdir -p results/notebooks && papermill --no-progress-bar --log-level WARNING

stages:
  channel_model:
    cmd: ${nb} notebooks/01_channel_model.ipynb results/notebooks/01_channel_model.ipynb
    deps:
      - notebooks/01_channel_model.ipynb
      - laeutils/channel.py
      - laeutils/shadowing.py
      - laeutils/mobility.py
      - laeutils/plots.py
    params:
      - run
      - grid
      - channel
      - mobility
      - dataset.seed
    outs:
      - results/notebooks/01_channel_model.ipynb: {cache: false}
      - results/tables/01_channel_constants.csv: {cache: false}
      - results/tables/01_channel_constants.md: {cache: false}
      - results/figures/01_los_and_path_loss.png: {cache: false}
      - results/figures/01_los_and_path_loss.pdf: {cache: false}
      - results/figures/01_shadowing.png: {cache: false}
      - results/figures/01_shadowing.pdf: {cache: false}
      - results/figures/01_example_power_map.png: {cache: false}
      - results/figures/01_example_power_map.pdf: {cache: false}

  dataset:
    cmd: ${nb} notebooks/02_dataset.ipynb results/notebooks/02_dataset.ipynb
    deps:
      - notebooks/02_dataset.ipynb
      - laeutils/dataset.py
      - laeutils/channel.py
      - laeutils/shadowing.py
      - laeutils/mobility.py
      - laeutils/plots.py
    params:
      - run
      - grid
      - channel
      - mobility
      - dataset
    outs:
      - data/dataset
      - results/notebooks/02_dataset.ipynb: {cache: false}
      - results/tables/02_dataset_summary.csv: {cache: false}
      - results/tables/02_dataset_summary.md: {cache: false}
      - results/figures/02_slot_frames.png: {cache: false}
      - results/figures/02_slot_frames.pdf: {cache: false}
      - results/figures/02_ue_tracks.png: {cache: false}
      - results/figures/02_ue_tracks.pdf: {cache: false}
      - results/figures/02_dbm_histogram.png: {cache: false}
      - results/figures/02_dbm_histogram.pdf: {cache: false}
    metrics:
      - results/metrics/dataset.json: {cache: false}

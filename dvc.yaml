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

  recmae:
    cmd: ${nb} notebooks/03_recmae_training.ipynb results/notebooks/03_recmae_training.ipynb
    deps:
      - notebooks/03_recmae_training.ipynb
      - data/dataset
      - laeutils/recmae.py
      - laeutils/recmae_fit.py
      - laeutils/training.py
      - laeutils/masks.py
      - laeutils/reconstruct.py
      - laeutils/evaluation.py
      - laeutils/plots.py
    params:
      - run
      - grid
      - dataset.frames_per_slot
      - recmae
      - evaluation
    outs:
      - data/recmae:
          persist: true        # keep the checkpoint between runs, so an interrupted training resumes
      - results/notebooks/03_recmae_training.ipynb: {cache: false}
      - results/tables/03_recmae_size_timing.csv: {cache: false}
      - results/tables/03_recmae_size_timing.md: {cache: false}
      - results/tables/03_recmae_training_curve.csv: {cache: false}
      - results/tables/03_recmae_training_curve.md: {cache: false}
      - results/tables/03_recmae_inference_patch_mask.csv: {cache: false}
      - results/tables/03_recmae_inference_patch_mask.md: {cache: false}
      - results/tables/03_recmae_eval.csv: {cache: false}
      - results/tables/03_recmae_eval.md: {cache: false}
      - results/tables/03_recmae_eval_per_seed.csv: {cache: false}
      - results/tables/03_recmae_eval_per_seed.md: {cache: false}
      - results/figures/03_recmae_training_curve.png: {cache: false}
      - results/figures/03_recmae_training_curve.pdf: {cache: false}
      - results/figures/03_recmae_example.png: {cache: false}
      - results/figures/03_recmae_example.pdf: {cache: false}
    metrics:
      - results/metrics/recmae.json: {cache: false}

  baselines:
    cmd: ${nb} notebooks/04_baselines.ipynb results/notebooks/04_baselines.ipynb
    deps:
      - notebooks/04_baselines.ipynb
      - data/dataset
      - data/recmae
      - docs/paper_reported.yaml
      - laeutils/ae.py
      - laeutils/kriging.py
      - laeutils/interpolators.py
      - laeutils/comparison.py
      - laeutils/recmae.py
      - laeutils/recmae_fit.py
      - laeutils/training.py
      - laeutils/masks.py
      - laeutils/reconstruct.py
      - laeutils/evaluation.py
      - laeutils/channel.py
      - laeutils/plots.py
    params:
      - run
      - grid
      - channel
      - dataset.frames_per_slot
      - recmae
      - ae
      - evaluation
    outs:
      - data/ae:
          persist: true
      - results/notebooks/04_baselines.ipynb: {cache: false}
      - results/tables/04_ae_training_curve.csv: {cache: false}
      - results/tables/04_ae_training_curve.md: {cache: false}
      - results/tables/04_kriging_check.csv: {cache: false}
      - results/tables/04_kriging_check.md: {cache: false}
      - results/tables/04_reconstruction_per_seed.csv: {cache: false}
      - results/tables/04_reconstruction_per_seed.md: {cache: false}
      - results/tables/table_II_reconstruction.csv: {cache: false}
      - results/tables/table_II_reconstruction.md: {cache: false}
      - results/tables/table_II.csv: {cache: false}
      - results/tables/table_II.md: {cache: false}
      - results/tables/table_II.tex: {cache: false}
      - results/figures/04_ae_training_curve.png: {cache: false}
      - results/figures/04_ae_training_curve.pdf: {cache: false}
      - results/figures/fig_ex1_reconstruction.png: {cache: false}
      - results/figures/fig_ex1_reconstruction.pdf: {cache: false}
      - results/paper_comparison.md: {cache: false}
    metrics:
      - results/metrics/reconstruction.json: {cache: false}

  planning_reconstructor:
    cmd: ${nb} notebooks/05_planning_reconstructor.ipynb results/notebooks/05_planning_reconstructor.ipynb
    deps:
      - notebooks/05_planning_reconstructor.ipynb
      - data/dataset
      - data/recmae
      - laeutils/sensors.py
      - laeutils/recmae.py
      - laeutils/recmae_fit.py
      - laeutils/training.py
      - laeutils/kriging.py
      - laeutils/interpolators.py
      - laeutils/reconstruct.py
      - laeutils/evaluation.py
      - laeutils/plots.py
    params:
      - run
      - grid
      - recmae
      - planning_rec
      - planning
      - evaluation.batch_size
    outs:
      - data/planning_rec:
          persist: true
      - results/notebooks/05_planning_reconstructor.ipynb: {cache: false}
      - results/tables/05_planning_rec_training_curve.csv: {cache: false}
      - results/tables/05_planning_rec_training_curve.md: {cache: false}
      - results/tables/05_planning_reconstructor.csv: {cache: false}
      - results/tables/05_planning_reconstructor.md: {cache: false}
      - results/figures/05_planning_rec_training_curve.png: {cache: false}
      - results/figures/05_planning_rec_training_curve.pdf: {cache: false}
      - results/figures/05_planning_rec_example.png: {cache: false}
      - results/figures/05_planning_rec_example.pdf: {cache: false}
    metrics:
      - results/metrics/planning_reconstructor.json: {cache: false}

  planning:
    cmd: ${nb} notebooks/06_planning.ipynb results/notebooks/06_planning.ipynb
    deps:
      - notebooks/06_planning.ipynb
      - data/dataset
      - data/planning_rec
      - laeutils/env.py
      - laeutils/sensors.py
      - laeutils/planners.py
      - laeutils/recmae.py
      - laeutils/recmae_fit.py
      - laeutils/kriging.py
      - laeutils/interpolators.py
      - laeutils/reconstruct.py
      - laeutils/plots.py
    params:
      - run
      - grid
      - recmae.r_patch_inference
      - planning
      - evaluation.batch_size
    outs:
      - results/notebooks/06_planning.ipynb: {cache: false}
      - results/tables/06_planning_heuristics.csv: {cache: false}
      - results/tables/06_planning_heuristics.md: {cache: false}
      - results/figures/06_planning_per_slot_mse.png: {cache: false}
      - results/figures/06_planning_per_slot_mse.pdf: {cache: false}
      - results/figures/06_planning_trajectory.png: {cache: false}
      - results/figures/06_planning_trajectory.pdf: {cache: false}
    metrics:
      - results/metrics/planning.json: {cache: false}

# The pipeline, one stage per notebook. Each stage runs its notebook with papermill (parameters from
# params.yaml, out_dir=results, data_dir=data; through laeutils.pipeline.notebook, which stores the executed copy without
# papermill's timestamps, so a rerun that changes no result changes no notebook), writes the executed copy,
# figures, tables and metrics to results/ (committed, cache: false) and its data and checkpoints to data/
# (DVC-cached, git-ignored). Every stage depends on exactly the laeutils files its notebook and laeutils.pipeline.notebook
# import, directly or transitively (`python -m laeutils.core.deps notebooks/NN_*.ipynb laeutils/pipeline/notebook.py`;
# tests/test_pipeline.py checks it), so `dvc repro` reruns exactly the stages whose notebook, code, parameters or inputs changed; `dvc dag` draws the flow.
# Progress: papermill's cell bar, and each notebook's own bars ("RecMAE epochs", "Kriging: slots") in
# the terminal (LAE_PROGRESS=text writes them to the kernel's stderr, and the kernel laeutils-pipeline, installed by
# `make env` (laeutils/pipeline/kernel.py), does not copy its stderr into the executed notebook).
vars:
  - nb: >-
      mkdir -p results/notebooks && LAE_PROGRESS=text python -m laeutils.pipeline.notebook --progress-bar --log-level WARNING -k laeutils-pipeline
      -p out_dir results -p data_dir data

stages:
  channel_model:
    cmd: ${nb} notebooks/01_channel_model.ipynb results/notebooks/01_channel_model.ipynb
    deps:
      - notebooks/01_channel_model.ipynb
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/device.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/pipeline/__init__.py
      - laeutils/pipeline/notebook.py
      - laeutils/pipeline/runtime.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/channel.py
      - laeutils/reporting/files.py
      - laeutils/reporting/plots.py
      - laeutils/reporting/show.py
      - laeutils/reporting/takeaways.py
      - laeutils/reporting/text.py
      - laeutils/world/__init__.py
      - laeutils/world/channel.py
      - laeutils/world/mobility.py
      - laeutils/world/shadowing.py
    params:
      - run
      - grid
      - channel
      - mobility
      - dataset.seed
    outs:
      - results/notebooks/01_channel_model.ipynb: {cache: false}
      - results/timings/01_channel_model.json: {cache: false}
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
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/device.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/progress.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/pipeline/__init__.py
      - laeutils/pipeline/notebook.py
      - laeutils/pipeline/runtime.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/files.py
      - laeutils/reporting/plots.py
      - laeutils/reporting/show.py
      - laeutils/reporting/takeaways.py
      - laeutils/reporting/text.py
      - laeutils/world/__init__.py
      - laeutils/world/channel.py
      - laeutils/world/dataset.py
      - laeutils/world/mobility.py
      - laeutils/world/shadowing.py
    params:
      - run
      - grid
      - channel
      - mobility
      - dataset
    outs:
      - data/dataset
      - results/notebooks/02_dataset.ipynb: {cache: false}
      - results/timings/02_dataset.json: {cache: false}
      - results/tables/02_dataset_summary.csv: {cache: false}
      - results/tables/02_dataset_summary.md: {cache: false}
      - results/figures/02_slot_frames.png: {cache: false}
      - results/figures/02_slot_frames.pdf: {cache: false}
      - results/figures/02_ue_tracks.png: {cache: false}
      - results/figures/02_ue_tracks.pdf: {cache: false}
      - results/figures/02_dbm_histogram.png: {cache: false}
      - results/figures/02_dbm_histogram.pdf: {cache: false}
      - results/metrics/dataset.json: {cache: false}

  recmae:
    cmd: ${nb} notebooks/03_recmae_training.ipynb results/notebooks/03_recmae_training.ipynb
    deps:
      - notebooks/03_recmae_training.ipynb
      - data/dataset
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/checkpoint.py
      - laeutils/core/device.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/progress.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/core/shipped.py
      - laeutils/pipeline/__init__.py
      - laeutils/pipeline/notebook.py
      - laeutils/pipeline/runtime.py
      - laeutils/reconstruction/__init__.py
      - laeutils/reconstruction/api.py
      - laeutils/reconstruction/evaluation.py
      - laeutils/reconstruction/learned.py
      - laeutils/reconstruction/masks.py
      - laeutils/reconstruction/recmae.py
      - laeutils/reconstruction/recmae_fit.py
      - laeutils/reconstruction/training.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/files.py
      - laeutils/reporting/paper.py
      - laeutils/reporting/plots.py
      - laeutils/reporting/reconstruction.py
      - laeutils/reporting/show.py
      - laeutils/reporting/takeaways.py
      - laeutils/reporting/text.py
      - laeutils/world/__init__.py
      - laeutils/world/channel.py
      - laeutils/world/dataset.py
      - laeutils/world/mobility.py
      - laeutils/world/shadowing.py
    params:
      - run
      - grid
      - channel
      - mobility
      - dataset
      - recmae
      - evaluation
    outs:
      - data/recmae:
          persist: true   # keep the checkpoint between runs: an interrupted training resumes
      - results/notebooks/03_recmae_training.ipynb: {cache: false}
      - results/timings/03_recmae_training.json: {cache: false}
      - results/timings/03_recmae_inference.csv: {cache: false}
      - results/timings/03_recmae_inference.md: {cache: false}
      - results/timings/03_recmae_size_timing.csv: {cache: false}   # a measurement: parameters and time per step
      - results/timings/03_recmae_size_timing.md: {cache: false}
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
      - results/metrics/recmae.json: {cache: false}

  baselines:
    cmd: ${nb} notebooks/04_baselines.ipynb results/notebooks/04_baselines.ipynb
    deps:
      - notebooks/04_baselines.ipynb
      - data/dataset
      - data/recmae
      - docs/paper_reported.yaml
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/checkpoint.py
      - laeutils/core/device.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/progress.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/core/shipped.py
      - laeutils/pipeline/__init__.py
      - laeutils/pipeline/notebook.py
      - laeutils/pipeline/runtime.py
      - laeutils/reconstruction/__init__.py
      - laeutils/reconstruction/ae.py
      - laeutils/reconstruction/api.py
      - laeutils/reconstruction/evaluation.py
      - laeutils/reconstruction/interpolators.py
      - laeutils/reconstruction/kriging.py
      - laeutils/reconstruction/learned.py
      - laeutils/reconstruction/masks.py
      - laeutils/reconstruction/recmae.py
      - laeutils/reconstruction/recmae_fit.py
      - laeutils/reconstruction/recmae_residual.py
      - laeutils/reconstruction/training.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/files.py
      - laeutils/reporting/paper.py
      - laeutils/reporting/plots.py
      - laeutils/reporting/reconstruction.py
      - laeutils/reporting/show.py
      - laeutils/reporting/takeaways.py
      - laeutils/reporting/text.py
      - laeutils/world/__init__.py
      - laeutils/world/channel.py
      - laeutils/world/dataset.py
      - laeutils/world/mobility.py
      - laeutils/world/shadowing.py
    params:
      - run
      - grid
      - channel
      - mobility
      - dataset
      - recmae
      - recmae_tps
      - ae
      - evaluation
    outs:
      - data/ae:
          persist: true   # keep the checkpoint between runs: an interrupted training resumes
      - data/recmae_tps:
          persist: true
      - results/notebooks/04_baselines.ipynb: {cache: false}
      - results/timings/04_baselines.json: {cache: false}
      - results/tables/04_ae_training_curve.csv: {cache: false}
      - results/tables/04_ae_training_curve.md: {cache: false}
      - results/tables/04_kriging_check.csv: {cache: false}
      - results/tables/04_kriging_check.md: {cache: false}
      - results/timings/04_kriging_check.csv: {cache: false}
      - results/timings/04_kriging_check.md: {cache: false}
      - results/tables/04_recmae_tps_training_curve.csv: {cache: false}
      - results/tables/04_recmae_tps_training_curve.md: {cache: false}
      - results/tables/04_recmae_tps_inference_patch_mask.csv: {cache: false}
      - results/tables/04_recmae_tps_inference_patch_mask.md: {cache: false}
      - results/tables/04_reconstruction_per_seed.csv: {cache: false}
      - results/tables/04_reconstruction_per_seed.md: {cache: false}
      - results/tables/table_II_reconstruction.csv: {cache: false}
      - results/tables/table_II_reconstruction.md: {cache: false}
      - results/tables/table_II_mse_by_rho.csv: {cache: false}
      - results/tables/table_II_mse_by_rho.md: {cache: false}
      - results/tables/table_II.csv: {cache: false}
      - results/tables/table_II.md: {cache: false}
      - results/tables/table_II.tex: {cache: false}
      - results/timings/table_II_time.csv: {cache: false}
      - results/timings/table_II_time.md: {cache: false}
      - results/figures/04_ae_training_curve.png: {cache: false}
      - results/figures/04_ae_training_curve.pdf: {cache: false}
      - results/figures/04_recmae_tps_training_curve.png: {cache: false}
      - results/figures/04_recmae_tps_training_curve.pdf: {cache: false}
      - results/figures/fig_ex1_reconstruction.png: {cache: false}
      - results/figures/fig_ex1_reconstruction.pdf: {cache: false}
      - results/comparison/reconstruction.md: {cache: false}
      - results/metrics/reconstruction.json: {cache: false}

  planning_reconstructor:
    cmd: ${nb} notebooks/05_planning_reconstructor.ipynb results/notebooks/05_planning_reconstructor.ipynb
    deps:
      - notebooks/05_planning_reconstructor.ipynb
      - data/dataset
      - data/recmae
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/checkpoint.py
      - laeutils/core/device.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/progress.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/core/shipped.py
      - laeutils/pipeline/__init__.py
      - laeutils/pipeline/notebook.py
      - laeutils/pipeline/runtime.py
      - laeutils/planning/__init__.py
      - laeutils/planning/sensors.py
      - laeutils/reconstruction/__init__.py
      - laeutils/reconstruction/api.py
      - laeutils/reconstruction/evaluation.py
      - laeutils/reconstruction/interpolators.py
      - laeutils/reconstruction/kriging.py
      - laeutils/reconstruction/learned.py
      - laeutils/reconstruction/masks.py
      - laeutils/reconstruction/recmae.py
      - laeutils/reconstruction/recmae_fit.py
      - laeutils/reconstruction/training.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/files.py
      - laeutils/reporting/paper.py
      - laeutils/reporting/plots.py
      - laeutils/reporting/reconstruction.py
      - laeutils/reporting/show.py
      - laeutils/reporting/takeaways.py
      - laeutils/reporting/text.py
      - laeutils/world/__init__.py
      - laeutils/world/channel.py
      - laeutils/world/dataset.py
      - laeutils/world/mobility.py
      - laeutils/world/shadowing.py
    params:
      - run
      - grid
      - channel
      - mobility
      - dataset
      - recmae
      - planning_rec
      - planning.n_uavs
      - planning.static_spacing
      - planning.uav_footprint
      - planning.static_footprint
      - planning.seed
      - evaluation.batch_size
    outs:
      - data/planning_rec:
          persist: true   # keep the checkpoint between runs: an interrupted training resumes
      - results/notebooks/05_planning_reconstructor.ipynb: {cache: false}
      - results/timings/05_planning_reconstructor.json: {cache: false}
      - results/tables/05_planning_rec_training_curve.csv: {cache: false}
      - results/tables/05_planning_rec_training_curve.md: {cache: false}
      - results/tables/05_planning_reconstructor.csv: {cache: false}
      - results/tables/05_planning_reconstructor.md: {cache: false}
      - results/figures/05_planning_rec_training_curve.png: {cache: false}
      - results/figures/05_planning_rec_training_curve.pdf: {cache: false}
      - results/figures/05_planning_rec_example.png: {cache: false}
      - results/figures/05_planning_rec_example.pdf: {cache: false}
      - results/metrics/planning_reconstructor.json: {cache: false}

  planning:   # heuristics and ground-truth yardsticks (one-step oracle, placement floor) on the test episodes
    cmd: ${nb} notebooks/06_planning.ipynb results/notebooks/06_planning.ipynb
    deps:
      - notebooks/06_planning.ipynb
      - data/dataset
      - data/recmae
      - data/planning_rec
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/checkpoint.py
      - laeutils/core/deps.py
      - laeutils/core/device.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/progress.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/core/shipped.py
      - laeutils/pipeline/__init__.py
      - laeutils/pipeline/notebook.py
      - laeutils/pipeline/runtime.py
      - laeutils/planning/__init__.py
      - laeutils/planning/cache.py
      - laeutils/planning/env.py
      - laeutils/planning/evaluation.py
      - laeutils/planning/planners.py
      - laeutils/planning/protocol.py
      - laeutils/planning/rewards.py
      - laeutils/planning/sensors.py
      - laeutils/planning/yardsticks.py
      - laeutils/reconstruction/__init__.py
      - laeutils/reconstruction/api.py
      - laeutils/reconstruction/interpolators.py
      - laeutils/reconstruction/kriging.py
      - laeutils/reconstruction/learned.py
      - laeutils/reconstruction/masks.py
      - laeutils/reconstruction/recmae.py
      - laeutils/reconstruction/recmae_fit.py
      - laeutils/reconstruction/training.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/files.py
      - laeutils/reporting/plots.py
      - laeutils/reporting/show.py
      - laeutils/reporting/takeaways.py
      - laeutils/reporting/text.py
      - laeutils/world/__init__.py
      - laeutils/world/channel.py
      - laeutils/world/dataset.py
      - laeutils/world/mobility.py
      - laeutils/world/shadowing.py
    params:
      - run
      - grid
      - channel
      - mobility
      - dataset
      - recmae.r_patch_inference
      - planning
      - evaluation.batch_size
    outs:
      - data/planning:   # cached results by what they depend on: a rerun after a figure edit takes seconds
          persist: true
      - results/notebooks/06_planning.ipynb: {cache: false}
      - results/timings/06_planning.json: {cache: false}
      - results/tables/06_planning_heuristics.csv: {cache: false}
      - results/tables/06_planning_heuristics.md: {cache: false}
      - results/tables/06_planning_cumulative_mse.csv: {cache: false}
      - results/tables/06_planning_cumulative_mse.md: {cache: false}
      - results/tables/06_planning_per_slot.csv: {cache: false}
      - results/tables/06_planning_per_slot.md: {cache: false}
      - results/tables/06_planning_per_slot_wide.csv: {cache: false}
      - results/tables/06_planning_per_slot_wide.md: {cache: false}
      - results/figures/06_planning_per_slot_mse.png: {cache: false}
      - results/figures/06_planning_per_slot_mse.pdf: {cache: false}
      - results/figures/06_planning_trajectory.png: {cache: false}
      - results/figures/06_planning_trajectory.pdf: {cache: false}
      - results/metrics/planning_heuristics.json: {cache: false}

  train_planner:   # one training run per entry of planner_runs (params.yaml): stage train_planner@<run>
    foreach: ${planner_runs}
    do:
      cmd: mkdir -p results/notebooks/07_planner_training && ${nb} -p run ${key}
        notebooks/07_planner_training.ipynb results/notebooks/07_planner_training/${key}.ipynb
      deps:
        - notebooks/07_planner_training.ipynb
        - data/dataset
        - data/recmae
        - data/planning_rec
        - laeutils/__init__.py
        - laeutils/core/__init__.py
        - laeutils/core/checkpoint.py
        - laeutils/core/deps.py
        - laeutils/core/device.py
        - laeutils/core/io.py
        - laeutils/core/names.py
        - laeutils/core/params.py
        - laeutils/core/paths.py
        - laeutils/core/progress.py
        - laeutils/core/settings/__init__.py
        - laeutils/core/settings/fields.py
        - laeutils/core/settings/planners.py
        - laeutils/core/settings/planning.py
        - laeutils/core/settings/reconstruction.py
        - laeutils/core/settings/world.py
        - laeutils/core/settled.py
        - laeutils/core/shipped.py
        - laeutils/pipeline/__init__.py
        - laeutils/pipeline/notebook.py
        - laeutils/pipeline/runtime.py
        - laeutils/planning/__init__.py
        - laeutils/planning/cache.py
        - laeutils/planning/diagnostics.py
        - laeutils/planning/diffusion.py
        - laeutils/planning/env.py
        - laeutils/planning/evaluation.py
        - laeutils/planning/maddpg.py
        - laeutils/planning/networks.py
        - laeutils/planning/planners.py
        - laeutils/planning/replay.py
        - laeutils/planning/rewards.py
        - laeutils/planning/runs.py
        - laeutils/planning/sensors.py
        - laeutils/planning/trainer.py
        - laeutils/planning/yardsticks.py
        - laeutils/reconstruction/__init__.py
        - laeutils/reconstruction/api.py
        - laeutils/reconstruction/interpolators.py
        - laeutils/reconstruction/kriging.py
        - laeutils/reconstruction/learned.py
        - laeutils/reconstruction/masks.py
        - laeutils/reconstruction/recmae.py
        - laeutils/reconstruction/recmae_fit.py
        - laeutils/reconstruction/training.py
        - laeutils/reporting/__init__.py
        - laeutils/reporting/files.py
        - laeutils/reporting/paper.py
        - laeutils/reporting/planning.py
        - laeutils/reporting/plots.py
        - laeutils/reporting/show.py
        - laeutils/reporting/takeaways.py
        - laeutils/reporting/text.py
        - laeutils/world/__init__.py
        - laeutils/world/channel.py
        - laeutils/world/dataset.py
        - laeutils/world/mobility.py
        - laeutils/world/shadowing.py
      params:
        - run
        - grid
        - channel
        - mobility
        - dataset
        - recmae.r_patch_inference
        - planning.init_positions
        - planning.max_move
        - planning.uav_footprint
        - planning.static_footprint
        - planning.history
        - planning.reward_offset
        - planning.repeats
        - planning.seed
        - evaluation.batch_size
        - planner_training
        - planner_runs.${key}
      outs:
        - data/planners/${key}:   # policy.pt: actor, critic, training log; a finished one with the same settings is
            persist: true         # reused on rerun (delete the folder to retrain); an interrupted run resumes
        - results/notebooks/07_planner_training/${key}.ipynb: {cache: false}
        - results/timings/07_planner_${key}.json: {cache: false}
        - results/planners/${key}/curve.csv: {cache: false}
        - results/planners/${key}/curve.md: {cache: false}
        - results/planners/${key}/metrics.json: {cache: false}
      plots:   # rewritten every iteration while the run trains: `dvc plots show` shows a collapse as it happens
        - results/planners/${key}/diagnostics.csv:
            cache: false
            x: episodes
            y: diagnostics_saturated_share
            title: ${key}, share of saturated actions (|a| > 0.99) while training
            y_label: share of the noiseless actions

  planning_comparison:   # every run of train_planner beside the heuristics: Fig. ex2_1, Fig. ex2, the planning claims
    cmd: ${nb} notebooks/08_planning_comparison.ipynb results/notebooks/08_planning_comparison.ipynb
    deps:
      - notebooks/08_planning_comparison.ipynb
      - data/dataset
      - data/recmae
      - data/planners              # every run's policy (Fig. ex2 replays MADP's)
      - results/planners           # every run's metrics.json and learning curve
      - results/metrics/planning_heuristics.json
      - docs/paper_reported.yaml
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/checkpoint.py
      - laeutils/core/deps.py
      - laeutils/core/device.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/progress.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/core/shipped.py
      - laeutils/pipeline/__init__.py
      - laeutils/pipeline/notebook.py
      - laeutils/pipeline/runtime.py
      - laeutils/planning/__init__.py
      - laeutils/planning/cache.py
      - laeutils/planning/diagnostics.py
      - laeutils/planning/diffusion.py
      - laeutils/planning/env.py
      - laeutils/planning/evaluation.py
      - laeutils/planning/maddpg.py
      - laeutils/planning/networks.py
      - laeutils/planning/planners.py
      - laeutils/planning/replay.py
      - laeutils/planning/rewards.py
      - laeutils/planning/runs.py
      - laeutils/planning/sensors.py
      - laeutils/planning/trainer.py
      - laeutils/planning/yardsticks.py
      - laeutils/reconstruction/__init__.py
      - laeutils/reconstruction/api.py
      - laeutils/reconstruction/interpolators.py
      - laeutils/reconstruction/kriging.py
      - laeutils/reconstruction/learned.py
      - laeutils/reconstruction/masks.py
      - laeutils/reconstruction/recmae.py
      - laeutils/reconstruction/recmae_fit.py
      - laeutils/reconstruction/training.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/figures.py
      - laeutils/reporting/files.py
      - laeutils/reporting/paper.py
      - laeutils/reporting/planning.py
      - laeutils/reporting/plots.py
      - laeutils/reporting/show.py
      - laeutils/reporting/takeaways.py
      - laeutils/reporting/text.py
      - laeutils/world/__init__.py
      - laeutils/world/channel.py
      - laeutils/world/dataset.py
      - laeutils/world/mobility.py
      - laeutils/world/shadowing.py
    params:
      - run
      - grid
      - channel
      - mobility
      - dataset
      - recmae.r_patch_inference
      - planning
      - planner_training
      - planner_runs
      - evaluation.batch_size
    outs:
      - results/notebooks/08_planning_comparison.ipynb: {cache: false}
      - results/timings/08_planning_comparison.json: {cache: false}
      - results/tables/08_planning_comparison.csv: {cache: false}
      - results/tables/08_planning_comparison.md: {cache: false}
      - results/figures/fig_ex2_1_planning.png: {cache: false}
      - results/figures/fig_ex2_1_planning.pdf: {cache: false}
      - results/figures/fig_ex2_trajectories.png: {cache: false}
      - results/figures/fig_ex2_trajectories.pdf: {cache: false}
      - results/comparison/planning.md: {cache: false}
      - results/metrics/planning.json: {cache: false}

  planning_settings:   # beyond the paper (a study, `make studies`): where planning matters: Random, Greedy, the oracle and the floor per start, move limit, footprint
    cmd: ${nb} notebooks/09_planning_settings.ipynb results/notebooks/09_planning_settings.ipynb
    deps:
      - notebooks/09_planning_settings.ipynb
      - data/dataset
      - data/recmae
      - data/planning_rec
      - docs/paper_reported.yaml
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/checkpoint.py
      - laeutils/core/deps.py
      - laeutils/core/device.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/progress.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/core/shipped.py
      - laeutils/pipeline/__init__.py
      - laeutils/pipeline/jobs.py
      - laeutils/pipeline/notebook.py
      - laeutils/pipeline/runtime.py
      - laeutils/planning/__init__.py
      - laeutils/planning/ablations.py
      - laeutils/planning/cache.py
      - laeutils/planning/diagnostics.py
      - laeutils/planning/diffusion.py
      - laeutils/planning/env.py
      - laeutils/planning/evaluation.py
      - laeutils/planning/maddpg.py
      - laeutils/planning/networks.py
      - laeutils/planning/planners.py
      - laeutils/planning/protocol.py
      - laeutils/planning/replay.py
      - laeutils/planning/rewards.py
      - laeutils/planning/runs.py
      - laeutils/planning/sensors.py
      - laeutils/planning/trainer.py
      - laeutils/planning/yardsticks.py
      - laeutils/reconstruction/__init__.py
      - laeutils/reconstruction/ae.py
      - laeutils/reconstruction/api.py
      - laeutils/reconstruction/evaluation.py
      - laeutils/reconstruction/interpolators.py
      - laeutils/reconstruction/kriging.py
      - laeutils/reconstruction/learned.py
      - laeutils/reconstruction/masks.py
      - laeutils/reconstruction/recmae.py
      - laeutils/reconstruction/recmae_fit.py
      - laeutils/reconstruction/recmae_residual.py
      - laeutils/reconstruction/scaling.py
      - laeutils/reconstruction/seeds.py
      - laeutils/reconstruction/training.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/figures.py
      - laeutils/reporting/files.py
      - laeutils/reporting/paper.py
      - laeutils/reporting/planning.py
      - laeutils/reporting/plots.py
      - laeutils/reporting/show.py
      - laeutils/reporting/takeaways.py
      - laeutils/reporting/text.py
      - laeutils/world/__init__.py
      - laeutils/world/channel.py
      - laeutils/world/dataset.py
      - laeutils/world/mobility.py
      - laeutils/world/shadowing.py
    params:
      - run
      - grid
      - channel
      - mobility
      - dataset
      - recmae.r_patch_inference
      - planning
      - evaluation.batch_size
      - planning_settings
    outs:
      - data/planning_settings:   # cached results by what they depend on: a rerun after a figure edit takes seconds
          persist: true
      - results/notebooks/09_planning_settings.ipynb: {cache: false}
      - results/studies/timings/09_planning_settings.json: {cache: false}
      - results/tables/09_planning_settings.csv: {cache: false}
      - results/tables/09_planning_settings.md: {cache: false}
      - results/figures/09_planning_settings.png: {cache: false}
      - results/figures/09_planning_settings.pdf: {cache: false}
      - results/studies/comparison/planning_settings.md: {cache: false}
      - results/studies/metrics/planning_settings.json: {cache: false}

  ablations:   # MADP vs static spacing and UAV count beside the yardsticks: Figs. ex2_2, ex2_3 (reads 09's cache if there)
    cmd: ${nb} notebooks/10_ablations.ipynb results/notebooks/10_ablations.ipynb
    deps:
      - notebooks/10_ablations.ipynb
      - data/dataset
      - data/recmae
      - data/planning_rec
      - data/planners              # the ablation runs' policies (replayed on the test episodes)
      - results/planners           # their learning curves
      - docs/paper_reported.yaml
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/checkpoint.py
      - laeutils/core/deps.py
      - laeutils/core/device.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/progress.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/core/shipped.py
      - laeutils/pipeline/__init__.py
      - laeutils/pipeline/notebook.py
      - laeutils/pipeline/runtime.py
      - laeutils/planning/__init__.py
      - laeutils/planning/ablations.py
      - laeutils/planning/cache.py
      - laeutils/planning/diagnostics.py
      - laeutils/planning/diffusion.py
      - laeutils/planning/env.py
      - laeutils/planning/evaluation.py
      - laeutils/planning/maddpg.py
      - laeutils/planning/networks.py
      - laeutils/planning/planners.py
      - laeutils/planning/replay.py
      - laeutils/planning/rewards.py
      - laeutils/planning/runs.py
      - laeutils/planning/sensors.py
      - laeutils/planning/trainer.py
      - laeutils/planning/yardsticks.py
      - laeutils/reconstruction/__init__.py
      - laeutils/reconstruction/api.py
      - laeutils/reconstruction/interpolators.py
      - laeutils/reconstruction/kriging.py
      - laeutils/reconstruction/learned.py
      - laeutils/reconstruction/masks.py
      - laeutils/reconstruction/recmae.py
      - laeutils/reconstruction/recmae_fit.py
      - laeutils/reconstruction/training.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/figures.py
      - laeutils/reporting/files.py
      - laeutils/reporting/paper.py
      - laeutils/reporting/planning.py
      - laeutils/reporting/plots.py
      - laeutils/reporting/show.py
      - laeutils/reporting/takeaways.py
      - laeutils/reporting/text.py
      - laeutils/world/__init__.py
      - laeutils/world/channel.py
      - laeutils/world/dataset.py
      - laeutils/world/mobility.py
      - laeutils/world/shadowing.py
    params:
      - run
      - grid
      - channel
      - mobility
      - dataset
      - recmae.r_patch_inference
      - planning
      - evaluation.batch_size
      - planner_training
      - planner_runs
      - ablations
    outs:
      - data/ablations:
          persist: true
      - results/notebooks/10_ablations.ipynb: {cache: false}
      - results/timings/10_ablations.json: {cache: false}
      - results/tables/10_ablations.csv: {cache: false}
      - results/tables/10_ablations.md: {cache: false}
      - results/figures/fig_ex2_2_spacing.png: {cache: false}
      - results/figures/fig_ex2_2_spacing.pdf: {cache: false}
      - results/figures/fig_ex2_3_uav_count.png: {cache: false}
      - results/figures/fig_ex2_3_uav_count.pdf: {cache: false}
      - results/comparison/ablations.md: {cache: false}
      - results/metrics/ablations.json: {cache: false}   # not a DVC metrics file: `dvc metrics show` is the headline's

  # The three studies write to results/studies/, which no main stage reads: `make repro` (dvc repro summary) skips
  # them, `make studies` runs them (minutes with the shipped results, hours from scratch). A bare `dvc repro` runs
  # them too.
  recmae_scaling:   # beyond the paper: RecMAE's test MSE against training epochs, a power law per width and ρ (long; nothing depends on it)
    cmd: ${nb} notebooks/11_recmae_scaling.ipynb results/notebooks/11_recmae_scaling.ipynb
    deps:
      - notebooks/11_recmae_scaling.ipynb
      - data/dataset
      - docs/paper_reported.yaml
      - results/metrics/reconstruction.json   # Kriging and TPS of Table II: the levels the curves are compared with
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/checkpoint.py
      - laeutils/core/device.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/progress.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/core/shipped.py
      - laeutils/pipeline/__init__.py
      - laeutils/pipeline/notebook.py
      - laeutils/pipeline/runtime.py
      - laeutils/reconstruction/__init__.py
      - laeutils/reconstruction/api.py
      - laeutils/reconstruction/evaluation.py
      - laeutils/reconstruction/learned.py
      - laeutils/reconstruction/masks.py
      - laeutils/reconstruction/recmae.py
      - laeutils/reconstruction/recmae_fit.py
      - laeutils/reconstruction/scaling.py
      - laeutils/reconstruction/training.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/figures.py
      - laeutils/reporting/files.py
      - laeutils/reporting/paper.py
      - laeutils/reporting/plots.py
      - laeutils/reporting/reconstruction.py
      - laeutils/reporting/show.py
      - laeutils/reporting/takeaways.py
      - laeutils/reporting/text.py
      - laeutils/world/__init__.py
      - laeutils/world/channel.py
      - laeutils/world/dataset.py
      - laeutils/world/mobility.py
      - laeutils/world/shadowing.py
    params:
      - run
      - dataset
      - recmae
      - recmae_scaling
      - evaluation
    outs:
      - data/recmae_scaling:
          persist: true   # one checkpoint per run: an interrupted study resumes
      - results/notebooks/11_recmae_scaling.ipynb: {cache: false}
      - results/studies/timings/11_recmae_scaling.json: {cache: false}
      - results/tables/11_recmae_scaling.csv: {cache: false}
      - results/tables/11_recmae_scaling.md: {cache: false}
      - results/tables/11_recmae_scaling_fit.csv: {cache: false}
      - results/tables/11_recmae_scaling_fit.md: {cache: false}
      - results/figures/11_recmae_scaling.png: {cache: false}
      - results/figures/11_recmae_scaling.pdf: {cache: false}
      - results/studies/comparison/recmae_scaling.md: {cache: false}
      - results/studies/metrics/recmae_scaling.json: {cache: false}

  training_seeds:   # beyond the paper: RecMAE, RecMAE-TPS and the AE over training seeds; the claim check on that spread
    cmd: ${nb} notebooks/12_training_seeds.ipynb results/notebooks/12_training_seeds.ipynb
    deps:
      - notebooks/12_training_seeds.ipynb
      - data/dataset
      - data/recmae
      - data/recmae_tps
      - data/ae
      - results/metrics/reconstruction.json   # the main runs' Table II rows (checked) and Kriging / TPS
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/checkpoint.py
      - laeutils/core/device.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/progress.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/core/shipped.py
      - laeutils/pipeline/__init__.py
      - laeutils/pipeline/notebook.py
      - laeutils/pipeline/runtime.py
      - laeutils/reconstruction/__init__.py
      - laeutils/reconstruction/ae.py
      - laeutils/reconstruction/api.py
      - laeutils/reconstruction/evaluation.py
      - laeutils/reconstruction/interpolators.py
      - laeutils/reconstruction/learned.py
      - laeutils/reconstruction/masks.py
      - laeutils/reconstruction/recmae.py
      - laeutils/reconstruction/recmae_fit.py
      - laeutils/reconstruction/recmae_residual.py
      - laeutils/reconstruction/scaling.py
      - laeutils/reconstruction/seeds.py
      - laeutils/reconstruction/training.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/figures.py
      - laeutils/reporting/files.py
      - laeutils/reporting/paper.py
      - laeutils/reporting/plots.py
      - laeutils/reporting/reconstruction.py
      - laeutils/reporting/show.py
      - laeutils/reporting/takeaways.py
      - laeutils/reporting/text.py
      - laeutils/world/__init__.py
      - laeutils/world/channel.py
      - laeutils/world/dataset.py
      - laeutils/world/mobility.py
      - laeutils/world/shadowing.py
    params:
      - run
      - grid
      - dataset
      - recmae
      - recmae_tps
      - ae
      - training_seeds
      - evaluation
    outs:
      - data/training_seeds:
          persist: true   # one checkpoint per (model, seed): an interrupted run resumes
      - results/notebooks/12_training_seeds.ipynb: {cache: false}
      - results/studies/timings/12_training_seeds.json: {cache: false}
      - results/tables/12_training_seeds.csv: {cache: false}
      - results/tables/12_training_seeds.md: {cache: false}
      - results/tables/12_training_seeds_per_run.csv: {cache: false}
      - results/tables/12_training_seeds_per_run.md: {cache: false}
      - results/figures/12_training_seeds.png: {cache: false}
      - results/figures/12_training_seeds.pdf: {cache: false}
      - results/studies/comparison/training_seeds.md: {cache: false}
      - results/studies/metrics/training_seeds.json: {cache: false}

  summary:   # results/summary.md (the headline numbers the README quotes) and results/paper_comparison.md (the parts joined)
    cmd: python -m laeutils.reporting.summary
    deps:
      - laeutils/__init__.py
      - laeutils/core/__init__.py
      - laeutils/core/io.py
      - laeutils/core/names.py
      - laeutils/core/params.py
      - laeutils/core/paths.py
      - laeutils/core/settings/__init__.py
      - laeutils/core/settings/fields.py
      - laeutils/core/settings/planners.py
      - laeutils/core/settings/planning.py
      - laeutils/core/settings/reconstruction.py
      - laeutils/core/settings/world.py
      - laeutils/core/settled.py
      - laeutils/reporting/__init__.py
      - laeutils/reporting/run_times.py
      - laeutils/reporting/summary.py
      - laeutils/reporting/text.py
      - laeutils/reporting/verdicts.py
      - results/metrics
      - results/comparison    # reconstruction.md (notebook 04), planning.md (notebook 08)
      - studies/teacher_distillation/results/distil.json   # the distillation study's verdict (a committed result)
    params:   # the profile (read from the stages' timing files) and its facts the summary states (test slots, UAVs, spacing)
      - profile
      - dataset.test_episodes
      - dataset.slots_per_episode
      - ablations.spacing_sweep_uavs
      - ablations.uav_sweep_spacing
    outs:
      - results/summary.md: {cache: false}
      - results/paper_comparison.md: {cache: false}
    metrics:   # the only metrics file: ~30 headline numbers for `dvc metrics show` / `dvc exp show` / `make exp`
      - results/headline.json: {cache: false}

# `dvc plots show` / `dvc plots diff`: training curves, Table II, the planners, and the key figures.
plots:
  - RecMAE training loss (training split):
      template: lines
      x: epoch
      y_label: loss (normalised units)
      y:
        results/tables/03_recmae_training_curve.csv: loss
  - AE training loss (training split):
      template: lines
      x: epoch
      y_label: loss (normalised units)
      y:
        results/tables/04_ae_training_curve.csv: loss
  - planning RecMAE fine-tuning loss (training split):
      template: lines
      x: epoch
      y_label: loss (normalised units)
      y:
        results/tables/05_planning_rec_training_curve.csv: loss
  - Table II, test MSE (dB²) vs sensing ratio (one colour per method; dash = revision):
      template: lines
      x: rho
      x_label: sensing ratio ρ
      y_label: test MSE (dB²)
      y:
        results/tables/table_II_mse_by_rho.csv: [recmae, recmae_tps, ae, kriging, tps, idw, nearest, genie]
  - heuristics, cumulative MSE (dB²), stage1 reward:
      template: bar_horizontal
      x: stage1
      x_label: cumulative MSE (dB²)
      y_label: planner
      y:
        results/tables/06_planning_cumulative_mse.csv: planner
  - heuristics, cumulative MSE (dB²), tps reward:
      template: bar_horizontal
      x: tps
      x_label: cumulative MSE (dB²)
      y_label: planner
      y:
        results/tables/06_planning_cumulative_mse.csv: planner
  - every planner, cumulative MSE (dB²), stage1 reward:
      template: bar_horizontal
      x: stage1_db2
      x_label: cumulative MSE (dB²)
      y_label: planner
      y:
        results/tables/08_planning_comparison.csv: planner
  - planners, error per slot (dB²) (one colour per reward/planner; dash = revision):
      template: lines
      x: slot
      y_label: E_t, MSE of the slot (dB²)
      y:
        results/tables/06_planning_per_slot_wide.csv: [stage1/random, stage1/lawnmower, stage1/greedy, stage1/static,
          stage1/oracle, stage1/present_oracle, stage1/open_loop, tps/random, tps/greedy]   # the cpu profile's columns
  - results/figures/fig_ex1_reconstruction.png
  - results/figures/03_recmae_training_curve.png
  - results/figures/06_planning_per_slot_mse.png
  - results/figures/06_planning_trajectory.png
  - results/figures/fig_ex2_1_planning.png
  - results/figures/fig_ex2_trajectories.png
  - results/figures/09_planning_settings.png
  - results/figures/fig_ex2_2_spacing.png
  - results/figures/fig_ex2_3_uav_count.png
  - results/figures/11_recmae_scaling.png
  - results/figures/12_training_seeds.png

# Copied from the paper for side-by-side comparison; the pipeline reads this copy, never the original.
# Figures the paper reports (paper.tex beside this file), transcribed for side-by-side comparison.
# Units as in the paper: MSE is in dB^2 on dBm power maps; times in seconds on 3x NVIDIA RTX A6000.
source: "Temporal Spectrum Cartography in Low-Altitude Economy Networks: A Generative AI Framework with Multi-Agent Learning (arXiv 2505.15571)"

table_I_settings:
  h_sensor_m: 50
  area_m: [256, 256]
  cell_m: [4, 4]
  grid: [64, 64]
  frequency_hz: 1.8e9
  encoder_layers: 12
  decoder_layers: 12
  heads: 12
  r_patch: 0.75
  r_pixel: 0.90
  d_corr_m: 50
  n_los: 2.2
  n_nlos: 3.8
  ue_tx_power_dbm: 20
  n_ues: [3, 5]
  frames_per_slot: 16        # T_i
  patch_size: [2, 8, 8]      # P_t, P_h, P_w
  sigma_nlos_db: 6
  a_los: 9.61
  b_los: 0.16
  ue_speed_mps: [1.0, 1.5]
  train_samples: 1000
  test_samples: 200
  train_epochs: 2000
  train_sensing_ratio: 0.10

table_II_reconstruction:      # mean +- std; "NA" = no repeats
  rho_0.10: {RecMAE: {mse: 0.39, mse_std: 0.00, time_s: 24.99}, AE: {mse: 0.56, mse_std: 0.00, time_s: 5.81}, Kriging: {mse: 0.54, time_s: 10973.5}}
  rho_0.05: {RecMAE: {mse: 0.53, mse_std: 0.01, time_s: 25.13}, AE: {mse: 1.88, mse_std: 0.05, time_s: 5.76}, Kriging: {mse: 1.65, time_s: 10191.4}}
  rho_0.03: {RecMAE: {mse: 0.90, mse_std: 0.02, time_s: 25.89}, AE: {mse: 7.95, mse_std: 0.14, time_s: 5.80}, Kriging: {mse: 2.11, time_s: 8754.06}}
  claimed_reduction_vs_AE: 0.8868       # at rho = 3%
  claimed_reduction_vs_Kriging: 0.5735  # at rho = 3%

planning_setup:
  slots_per_episode: 10      # n_T
  uav_footprint_cells: [3, 3]
  static_footprint_cells: [1, 1]
  max_move_cells: 2          # per slot, east-west or north-south
  training_episodes: 2000
  exploration_decay_episodes: 500
  lr_decay_from_episode: 1300
  reward: "30 - reconstruction error"
  denoising_steps: 6
  repeats_for_cumulative_mse: 5

fig_ex2_1_cumulative_mse:    # 4 UAVs, static spacing 16
  MADP: 50.00
  CNN-Attention: 95.04
  CNN: 153.91
  Random: 361.55

fig_ex2_2_static_spacing:    # MADP, 4 UAVs; "none" = no static sensors
  4: 20.34
  8: 34.10
  16: 50.00
  none: 225.71

fig_ex2_3_uav_count:         # MADP, static spacing 16
  4: 50.00
  3: 176.16
  2: 198.65
  1: 495.60

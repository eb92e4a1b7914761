"""Stage 1, reconstruction (Sections IV-A, V-A): the `Reconstructor` API, masks, Table II's protocol,
RecMAE and its training loop, and the baselines (AE, Kriging, classical interpolators)."""

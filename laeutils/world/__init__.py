"""The simulated world of Section III: channel model, shadowing, pedestrian mobility, the episode dataset."""

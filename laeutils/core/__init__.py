"""The foundations: folders, strict atomic files, parameters and their rules, devices, progress bars, checkpoints,
code digests and the shipped set. They import nothing of the layers above (tests/test_layers.py)."""

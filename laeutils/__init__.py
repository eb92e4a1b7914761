"""laeutils: channel model, datasets, reconstructors and planners for temporal spectrum cartography.

Reproduces "Temporal Spectrum Cartography in Low-Altitude Economy Networks: A Generative AI
Framework with Multi-Agent Learning" (arXiv 2505.15571). Units: dBm for powers, dB for losses,
dB² for MSE, m for lengths (cells where named so).
"""
__version__ = "0.1.0"

"""Figure helpers: what a panel says is what it shows."""
import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402

from laeutils import plots  # noqa: E402


def test_fig_ex1_error_panels_print_the_frame_mse_by_hand():
    """truth 0 dBm, a reconstruction 1 dB off everywhere in slot 1 and 3 dB off in slot 2: frame MSEs 1 and 9 dB²."""
    truth = np.zeros((2, 8, 8))
    recon = np.stack([np.ones((8, 8)), np.full((8, 8), 3.0)])
    mask = np.zeros((2, 8, 8), bool)
    mask[:, 2, 3] = True
    fig = plots.slots_comparison(truth, {"RecMAE": recon}, mask, area_m=32.0)
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert texts == ["frame MSE\n1.00 dB²", "frame MSE\n9.00 dB²"]
    assert all(t.get_fontsize() >= 8 for ax in fig.axes for t in ax.texts)  # readable at the saved size

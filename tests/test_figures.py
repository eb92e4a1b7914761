"""Figure helpers: what a panel says is what it shows."""
import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from laeutils.reporting import plots  # noqa: E402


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


def test_fig_ablation_keeps_its_legend_off_the_data():
    """Figs. ex2_2 / ex2_3: the legend of the MSE panels lies below them, where it can hide no marker (in an axis,
    it had hidden the paper's MADP crosses)."""
    from laeutils.planning.ablations import SLUGS
    from laeutils.reporting import figures

    rows = [{"sweep": "uavs", "value": str(m), "reward_reconstructor": kind, "madp_db2": 100.0 / m, "madp_std": 0.0,
             "seeds": 1, **{f"{s}_db2": 120.0 / m for s in SLUGS}} for kind in ("stage1", "tuned") for m in (1, 2)]
    curves = {str(m): [[{"episodes": e, "charts_episodic_return": float(e)} for e in range(10, 110, 10)]] for m in (1, 2)}
    fig = figures.fig_ablation(rows, "uavs", curves, ["stage1", "tuned"], 0.25, 0.65, 100, "number of UAVs",
                               paper={"1": 495.6, "2": 198.65})
    fig.canvas.draw()
    (legend,) = fig.legends
    assert all(ax.get_legend() is None for ax in fig.axes[:2])
    box = legend.get_window_extent()
    assert all(box.y1 <= ax.get_window_extent().y0 for ax in fig.axes[:2])  # wholly below the panels
    assert "MADP in the paper" in [t.get_text() for t in legend.get_texts()]


def test_the_trajectory_panel_shows_slots_spread_from_the_first_to_the_last():
    from laeutils.reporting.plots import shown_slots

    assert shown_slots(10) == [0, 3, 6, 9], "as notebook 06 showed them at n_T = 10"
    assert shown_slots(3) == [0, 1, 2] and shown_slots(1) == [0], "never a slot past the episode"
    assert shown_slots(5) == [0, 1, 3, 4]  # linspace(0, 4, 4) = 0, 1.33, 2.67, 4
    with pytest.raises(ValueError, match="n_slots=0"):
        shown_slots(0)


def test_a_planner_has_one_colour_by_slug_or_by_name():
    from laeutils.core import names

    assert names.colour_of("MADP") == names.COLOURS["madp"] == names.colour_of("MADP (trained on stage1)")
    assert names.colour_of("Present-field oracle (ground truth)") == names.COLOURS["present_oracle"]
    assert names.colour_of("no such planner") is None and names.colour_of("no such planner", "0.5") == "0.5"
    assert len(set(names.COLOURS.values())) == len(names.COLOURS)  # a colour means one planner

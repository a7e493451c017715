"""The engineering plots: unwrapped angles, wheel names, kW, references."""

from __future__ import annotations

import numpy as np

from skidsteer_env.scenarios import ScenarioOptions, run_scenario
from skidsteer_env.scenarios.plots import Panel, time_plot


def test_skid_turn_plot_unwraps_yaw_and_shows_the_paper():
    result = run_scenario("skid-turn", ScenarioOptions(params={"duration": 6.0}))
    fig = result.plots["skid_turn"](result.signals, result.summary)
    yaw_ax = fig.axes[0]
    yaw = yaw_ax.lines[0].get_ydata()
    assert yaw.min() < -180.0  # past the wrap, as the summary counts it
    assert abs(yaw[-1] - yaw[0] - result.summary["yaw_total_deg"]) < 1.0
    assert any(np.allclose(line.get_ydata(), -360.0) for line in yaw_ax.lines[1:])
    torque_left = fig.axes[2]
    names = [t.get_text() for t in torque_left.get_legend().get_texts()]
    # small multiples: three wheels a side, the paper's means as markers keyed once
    assert names == ["LF", "LM", "LR", "measured mean", "paper model mean"]
    assert fig._suptitle.get_text().splitlines()[0] == "skid turn - flat asphalt - prototype"
    roll = fig.axes[1]  # measured and the paper's model: references that look different
    refs = [(line.get_linestyle(), line.get_color()) for line in roll.lines[2:]]
    assert len(refs) == 2 and refs[0] != refs[1]
    fig.canvas.draw()
    for ax in fig.axes:  # every legend outside its data, right of the axes
        if ax.get_legend() is not None:
            legend = ax.get_legend().get_window_extent()
            assert legend.x0 >= ax.get_window_extent().x1, ax.get_ylabel()


def test_power_is_plotted_in_kw_with_words_in_the_legend():
    t = np.linspace(0.0, 1.0, 11)
    signals = {"time_s": t, "bus_power_w": np.full(11, 120e3), "battery_power_w": np.zeros(11)}
    fig = time_plot([Panel("power (kW)", ["bus_power_w", "battery_power_w"])], "x")(signals, {})
    ax = fig.axes[0]
    assert np.allclose(ax.lines[0].get_ydata(), 120.0)
    assert [x.get_text() for x in ax.get_legend().get_texts()] == ["bus (motors)", "battery"]


def test_reference_labels_sit_on_their_lines_apart():
    """Three references of the paper in one power panel (10, 15 and 150 kW): each labelled in
    words, no two labels on top of each other, none in the legend."""
    t = np.linspace(0.0, 10.0, 11)
    signals = {"time_s": t, "bus_power_w": np.linspace(0.0, 190e3, 11),
               "battery_power_w": np.linspace(0.0, 180e3, 11)}  # fmt: skip
    refs = [(150.0, "paper: peak bus"), (15.0, "paper: generator"), (10.0, "paper: engine")]
    panel = Panel("power (kW)", ["bus_power_w", "battery_power_w"], refs)
    fig = time_plot([panel], "x")(signals, {})
    ax = fig.axes[0]
    fig.canvas.draw()
    boxes = [text.get_window_extent() for text in ax.texts]
    assert sorted(text.get_text() for text in ax.texts) == sorted(r[1] for r in refs)
    for i, a in enumerate(boxes):
        assert all(not a.overlaps(b) for b in boxes[i + 1 :])
    assert [x.get_text() for x in ax.get_legend().get_texts()] == ["bus (motors)", "battery"]


def test_a_straight_course_map_is_readable_and_its_soils_keyed_each():
    """A straight run: the map a strip, not a line (the short side at least a quarter of the
    long), start and end both drawn; the run plot keys each soil under the track."""
    from skidsteer_env.scenarios.course_run import run_course

    result = run_course("flat", ScenarioOptions(), max_distance=20.0)
    fig = result.plots["map"](result.signals, result.summary)
    ax = fig.axes[0]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert (y1 - y0) >= 0.25 * (x1 - x0) * 0.99
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[:2] == ["start", "end"] and "soil: asphalt" in labels
    run = result.plots["run"](result.signals, result.summary)
    keys = [t.get_text() for t in run.axes[-1].get_legend().get_texts()]
    assert "soil: asphalt" in keys


def test_study_plots_show_physical_units_and_labels_apart():
    """The sweep's plots: inflation pressure on x in kPa (no 1e5 offset), each line keyed by
    its value with its unit; on the Pareto plot, labels of points that sit close do not meet."""
    import itertools
    from pathlib import Path

    import pandas as pd

    from skidsteer_env.study.plots import metric_figure, pareto_figure
    from skidsteer_env.study.schema import load_study

    study = load_study(Path(__file__).parents[1] / "assets/studies/mass-tire-pressure.yaml")
    grid = itertools.product(["dry-sand", "sandy-loam"], [6440, 7440, 9440], [80e3, 120e3, 250e3])
    rows = [{"status": "ok", "terrain": t, "chassis.mass": m, "tire.inflation_pressure": p,
             "mobility": 0.5 + 0.02 * k, "energy_per_km_kwh": 2.0 + 0.01 * k}
            for k, (t, m, p) in enumerate(grid)]  # fmt: skip
    table = pd.DataFrame(rows)
    fig = metric_figure(table, study, "mobility")
    fig.canvas.draw()
    ax = fig.axes[2]  # the pressure panel
    assert ax.get_xlabel() == "inflation pressure (kPa)"
    assert ax.xaxis.get_offset_text().get_text() == ""
    assert max(line.get_xdata().max() for line in ax.lines) == 250.0
    keys = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
    assert "inflation pressure 80 kPa" in keys or "terrain dry-sand" in keys
    pareto = pareto_figure(table, study)
    notes = [t for t in pareto.axes[0].texts if t.get_text()]
    boxes = [t.get_window_extent() for t in notes]
    assert len(boxes) == len(rows)  # a trade-off: every run on the front, close together
    for i, a in enumerate(boxes):
        assert all(not a.overlaps(b) for b in boxes[i + 1 :])
    assert "kPa" in notes[0].get_text() and "kg" in notes[0].get_text()

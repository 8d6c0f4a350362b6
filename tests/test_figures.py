"""Every figure the project writes, rendered from made-up data and checked for what can be checked (issue 23):
nothing drawn outside its axes, no legend over a data point, titles and legends inside the canvas, one marker
style per run, runs that took the same path named together, whole-number evaluation ticks; the run figure shows
alpha_1 and names the voided marker; the snapshot strip has a scale bar, a direction arrow and a time key.

Before: fig13's speed curves ran off the axis (the y range was cut at -top), fig14's stars sat on the axes'
edge and its legend over the data, fig11's titles ran off the canvas, five identical runs looked like one,
compare/slope_up's y range was squashed by -0.5 m/s, evaluations.png hid alpha_1 and the voided marker.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import PathCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from amphibot.report import Row  # noqa: E402
from amphibot.studies.conditions import CONDITIONS  # noqa: E402
from amphibot.studies.sweep import GRID_AMPLITUDES_DEG, GRID_PHASE_LAGS  # noqa: E402


@pytest.fixture
def figures(monkeypatch):
    """The figures a plotting function makes, kept open (it closes them after saving)."""
    plt.close("all")
    monkeypatch.setattr(plt, "close", lambda *a, **k: None)
    made: list = []
    yield lambda: made or made.extend(plt.figure(n) for n in plt.get_fignums()) or made
    monkeypatch.undo()
    plt.close("all")


def _points(ax) -> list[tuple[np.ndarray, float]]:
    """Display coordinates of every data point on ``ax`` with its marker radius [px]."""
    out = []
    for artist in ax.get_children():
        if isinstance(artist, Line2D) and artist.get_visible():
            x, y = artist.get_xdata(orig=False), artist.get_ydata(orig=False)
            if artist.get_transform() != ax.transData:  # axhline: x in axes coordinates; its y must be inside
                ys = np.asarray(y, float)
                pts = ax.transData.transform(np.column_stack([np.full(len(ys), ax.get_xlim()[0]), ys]))
                pts[:, 0] = ax.bbox.x0 + 1
                out += [(p, 0.0) for p in pts]
                continue
            radius = artist.get_markersize() / 2 * ax.figure.dpi / 72 if artist.get_marker() not in ("None", None, "") else 0
            pts = ax.transData.transform(np.column_stack([np.asarray(x, float), np.asarray(y, float)]))
            out += [(p, radius) for p in pts if np.all(np.isfinite(p))]
        elif isinstance(artist, PathCollection) and len(artist.get_offsets()):
            sizes = artist.get_sizes()
            pts = artist.get_offset_transform().transform(artist.get_offsets())
            for i, p in enumerate(pts):
                out.append((p, math.sqrt(sizes[i % len(sizes)]) / 2 * ax.figure.dpi / 72 if len(sizes) else 0.0))
    return out


def check(fig) -> None:
    """The rules of amphibot.media.figures, on a drawn figure."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    canvas = fig.bbox
    data_axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and ax.get_lines() + ax.collections]
    everything = []
    for ax in data_axes:
        box = ax.bbox
        for p, r in _points(ax):
            assert box.x0 - 0.5 <= p[0] - r and p[0] + r <= box.x1 + 0.5 and box.y0 - 0.5 <= p[1] - r \
                and p[1] + r <= box.y1 + 0.5, f"a point outside the axes {ax.get_title()!r}: {p}, radius {r:.1f}"
            everything.append(p)
        title = ax.title.get_window_extent(renderer)
        if ax.get_title():
            assert canvas.x0 <= title.x0 and title.x1 <= canvas.x1 and title.y1 <= canvas.y1, ax.get_title()
        markers = [line.get_marker() for line in ax.get_lines() if line.get_label().startswith("run")]
        assert len(markers) == len(set(markers)), f"one marker style per run: {markers}"
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None:
            continue
        box = legend.get_window_extent(renderer)
        assert canvas.x0 - 1 <= box.x0 and box.x1 <= canvas.x1 + 1 and canvas.y0 - 1 <= box.y0, "legend off the canvas"
        over = [p for p in everything if box.contains(*p)]
        assert not over, f"the legend of {ax.get_title()!r} covers {len(over)} data points"


def _grid(condition: str, speed) -> list[dict]:
    return [{"condition": condition, "amplitude_deg": a, "phase_lag": p, "amplitude_gain": 1.0,
             "speed_mps": speed(a, p), "voided": False} for a in GRID_AMPLITUDES_DEG for p in GRID_PHASE_LAGS]


def _run(condition: str, k: int, points, speeds) -> dict:
    return {"condition": condition, "run": k, "seed": k, "rows": [
        {"amplitude_rad": math.radians(a), "phase_lag": p, "amplitude_gain": g, "speed_mps": v, "voided": False}
        for (a, p, g), v in zip(points, speeds, strict=True)]}


def test_the_reproduce_figures_keep_every_point_inside_and_name_identical_runs(figures, tmp_path):
    from amphibot.studies.reproduce_report import _figures

    up, down = CONDITIONS["sim_up_0.4"], CONDITIONS["sim_down_1.0"]
    rng = np.random.default_rng(0)
    path = [(30.0, 0.75, 0.5), (0.0, 0.75, 0.5), (60.0, 1.5, 1.0), (0.0, 0.0, 0.3)] + [
        (float(a), float(p), 0.8) for a, p in zip(rng.uniform(0, 60, 20), rng.uniform(0, 1.5, 20), strict=True)]
    slide = [-0.6, -0.1, 0.03] + list(rng.uniform(0.0, 0.045, len(path) - 3))  # slides back 15x the forward speed
    runs = [_run(up.name, k, path, slide) for k in range(5)]  # five runs along the same path
    runs += [_run(down.name, k, path[: 10 + k], list(rng.uniform(0, 45, 10 + k))) for k in range(5)]
    grid = _grid(up.name, lambda a, p: 0.04 - 0.001 * abs(a - 50)) + _grid(down.name, lambda a, p: 40.0 - a / 2)
    _figures(tmp_path, [up, down], grid, runs)
    figs = figures()
    assert len(figs) == 2
    for fig in figs:
        check(fig)
    up_fig = next(f for f in figs if "up" in f.axes[0].get_title())
    labels = [line.get_label() for ax in up_fig.axes for line in ax.get_lines()]
    assert any(label.startswith("runs 0, 1, 2, 3, 4") and "same gaits" in label for label in labels), labels
    speed_axes = [ax for ax in up_fig.axes if ax.get_xlabel() == "evaluation"]
    assert speed_axes and speed_axes[0].get_ylim()[0] < -0.6, "the slide back is inside the axis, not cut off"
    assert all(float(t).is_integer() for t in speed_axes[0].get_xticks())


def test_a_long_title_is_wrapped_inside_the_canvas(figures, tmp_path):
    from amphibot.studies.reproduce_report import _figures

    flat = CONDITIONS["sim_flat_0.4"]
    assert len(flat.description) > 48
    _figures(tmp_path, [flat], _grid(flat.name, lambda a, p: 0.2), [_run(flat.name, 0, [(30, 0.75, 0.5)], [0.2])])
    [fig] = figures()
    check(fig)
    assert "\n" in fig.axes[0].get_title()


def test_the_run_figure_shows_alpha_1_and_names_the_voided_marker(figures, tmp_path):
    from amphibot.media.run_plot import plot_run

    rows = [Row(i, 0, math.radians(20 + i), 0.5 + 0.02 * i, 0.3 + 0.02 * i, 0.1 + 0.01 * i, False, "", 13.0 * i)
            for i in range(25)]
    rows.insert(3, Row(3, 0, math.radians(55.0), 1.4, 0.5, None, True, "left the arena", 40.0))
    plot_run(rows, tmp_path / "evaluations.png", "powell on flat at 1.0 Hz")
    [fig] = figures()
    check(fig)
    legends = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert any("voided" in t for t in legends), legends
    assert any("α₁" in ax.get_ylabel() for ax in fig.axes)
    for ax in fig.axes:
        if ax.get_xlabel() == "evaluation":
            assert all(float(t).is_integer() for t in ax.get_xticks())
    numbers = [t for t in fig.axes[0].texts]
    assert len(numbers) <= 12, "not every evaluation numbered (they overlapped)"


def test_the_comparison_keeps_the_forward_speeds_readable_beside_a_slide_back(figures, tmp_path):
    from amphibot.studies.compare import _plot

    rows = [{"speed_mps": v, "voided": False} for v in [-0.5, -0.2, 0.0, 0.05, 0.08, 0.09, 0.095]]
    summary = {"grid_best": {"speed_mps": 0.097}, "optimizers": [{"name": "powell"}, {"name": "genetic"}],
               "world": "slope_up", "frequency_hz": 1.0, "protocol": "simulation", "seeds": 2}
    runs = [{"optimizer": o, "rows": rows} for o in ("powell", "genetic")]
    _plot(tmp_path / "best_so_far.png", summary, runs)
    [fig] = figures()
    check(fig)
    ax = fig.axes[0]
    assert ax.get_yscale() == "symlog"
    low, high = (ax.transData.transform([[1, v]])[0][1] for v in (0.0, 0.097))
    assert high - low > 0.4 * ax.bbox.height, "0 .. the grid maximum takes a good part of the axis"


def test_the_snapshot_strip_has_a_scale_bar_a_direction_arrow_and_a_time_key(figures):
    from amphibot.media.video import annotate_strip, scale_bar_m

    assert scale_bar_m(0.002, 720) == 0.2 and scale_bar_m(0.05, 720) == 5.0
    image = np.full((240, 720, 3), 90, np.uint8)
    fig = annotate_strip(image, [2.0 + 0.12 * i for i in range(10)], 0.002, ((100.0, 120.0), (600.0, 110.0)))
    fig.canvas.draw()
    ax, key = fig.axes[0], fig.axes[1]
    assert any(line.get_gid() == "scale_bar" for line in ax.get_lines())
    assert any(t.get_text() == "0.2 m" for t in ax.texts)
    assert any(getattr(c, "get_gid", lambda: None)() == "direction" for c in ax.get_children())
    assert key.get_xlim() == pytest.approx((2.0, 3.08)) and "sim time" in key.get_xlabel()
    renderer = fig.canvas.get_renderer()
    for text in [*ax.texts, key.xaxis.label]:
        box = text.get_window_extent(renderer)
        assert fig.bbox.x0 <= box.x0 and box.x1 <= fig.bbox.x1 and fig.bbox.y0 <= box.y0 and box.y1 <= fig.bbox.y1

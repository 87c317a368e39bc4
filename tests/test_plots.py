"""naodyn.viz.plots: figures of the pattern and of the joint references (figs. 6.3–6.8), headless."""

from __future__ import annotations

from functools import lru_cache

import pytest
from matplotlib.figure import Figure

from naodyn import gait
from naodyn.errors import InvalidChoice
from naodyn.viz import plots


@lru_cache(maxsize=1)
def refs() -> gait.References:
    return gait.references(gait.TABLE_6_1, 0.01)


def test_pattern_figure_has_three_labelled_axes_with_the_pattern():
    fig = plots.pattern_figure(refs())
    assert isinstance(fig, Figure)
    axes = fig.get_axes()
    assert [ax.get_ylabel() for ax in axes] == ["x (m)", "y (m)", "z (m)"]
    assert axes[-1].get_xlabel() == "t (s)"
    x_pelvis = axes[0].get_lines()[0].get_ydata()
    assert x_pelvis[-1] == pytest.approx(refs().pelvis[-1, 0])


@pytest.mark.parametrize("quantity", plots.QUANTITIES)
@pytest.mark.parametrize("first", [1, 7])
def test_joint_figures_plot_the_references_with_units(quantity, first):
    r = refs()
    fig = plots.joints_figure(r, quantity, first, step=1)
    axes = fig.get_axes()
    assert len(axes) == 6
    assert all(ax.get_ylabel() == plots.QUANTITIES[quantity][1] for ax in axes)
    assert axes[0].get_title() == f"θ{first}"
    attr = plots.QUANTITIES[quantity][0]
    rows = r.step == 1
    assert list(axes[0].get_lines()[0].get_ydata()) == list(getattr(r, attr)[rows, first - 1])
    assert plots.THESIS_FIGURES[(quantity, first)] in fig.get_suptitle()


def test_thesis_figures_are_written(tmp_path):
    paths = plots.thesis_figures(refs(), tmp_path / "figs")
    assert sorted(paths) == ["fig_6_3", "fig_6_4", "fig_6_5", "fig_6_6", "fig_6_7", "fig_6_8", "pattern"]
    for path in paths.values():
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_arguments_name_the_choices():
    with pytest.raises(InvalidChoice, match="quantity 'jerk'"):
        plots.joints_figure(refs(), "jerk")
    with pytest.raises(InvalidChoice, match="first_joint 4"):
        plots.joints_figure(refs(), "position", 4)
    with pytest.raises(InvalidChoice, match="step 9"):
        plots.joints_figure(refs(), "position", 1, step=9)

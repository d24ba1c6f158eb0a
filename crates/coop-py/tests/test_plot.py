"""Plots render to PNG headless (no display; Figures without pyplot)."""

from __future__ import annotations

import io
import os

import pytest

pytest.importorskip("matplotlib")

import coop  # noqa: E402
import coop.plot as cp  # noqa: E402

from conftest import scenario_path  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


def png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=40)
    data = buf.getvalue()
    assert data.startswith(PNG) and len(data) > 2000
    return data


@pytest.fixture(scope="module", autouse=True)
def headless():
    old = os.environ.pop("DISPLAY", None)
    yield
    if old is not None:
        os.environ["DISPLAY"] = old


def test_search_plots(tmp_path):
    r = coop.run(scenario_path("low_uncertainty"), steps=20)
    png(cp.trajectories(r, "cooperative", steps=10))
    png(cp.metric(r))
    png(cp.metric(r, "uncertainty_pct"))
    fig = cp.search_figure(r, steps={"cooperative": 10})
    png(fig)
    assert len([a for a in fig.axes if a.get_visible()]) == 4
    log = tmp_path / "r.mcap"
    coop.run(scenario_path("high_uncertainty_2"), steps=20, log=log)
    png(cp.search_figure(str(log)))


def test_swarm_plots(tmp_path):
    log = tmp_path / "s.mcap"
    r = coop.run(scenario_path("swarm_async"), steps=60, log=log)
    png(cp.swarm_snapshots(r, times=[0, 10, 60]))
    png(cp.swarm_distances(r, until=30))
    png(cp.swarm_figure(log))
    png(cp.metric(r))
    with pytest.raises(coop.CoopError):
        cp.trajectories(r)
    with pytest.raises(coop.CoopError):
        cp.swarm_figure(coop.run(scenario_path("low_uncertainty"), steps=2))

"""The level set's band evaluation of a time-dependent field (trackers/levelset/band_velocity.py):
bitwise the run of the whole-grid evaluation, and only where the stage kernel reads."""
import numpy as np
import pytest

from trackbench import flows
from trackbench.trackers import get_tracker
from trackbench.trackers.levelset import band_velocity as bv


class Swirl(flows.VelocityField):
    """A field as a user writes one (no declaration): the single vortex reversed with period 1."""

    def velocity(self, x, y, t=0.0):
        a = np.cos(np.pi * t)
        return (a * np.sin(np.pi * x) ** 2 * np.sin(2 * np.pi * y), -a * np.sin(2 * np.pi * x) * np.sin(np.pi * y) ** 2)

    def stream_function(self, x, y, t=0.0):
        return np.cos(np.pi * t) * (np.sin(np.pi * x) * np.sin(np.pi * y)) ** 2 / np.pi


class SwirlVelocity(Swirl):
    """The same field given by its velocity alone: face-midpoint values."""

    stream_function = flows.VelocityField.stream_function


FIELDS = {"stream function": Swirl, "velocity only": SwirlVelocity,
          "separable": lambda: flows.SingleVortex(1.0)}
OPTIONS = [{}, {"band_width": 3.0}, {"reinit_order": 5, "reinit_every": 2}, {"reinit_tol": 0.01}]


def _pair(n, **params):
    grid = flows.Grid.square(n)
    whole = get_tracker("levelset")(grid, **params)
    whole.band_velocity = False
    band = get_tracker("levelset")(grid, **params)
    for trk in (whole, band):
        trk.initialize(flows.Circle((0.5, 0.72), 0.15))
    return whole, band


@pytest.mark.parametrize("params", OPTIONS)
@pytest.mark.parametrize("field", list(FIELDS))
def test_band_evaluation_gives_the_whole_grid_run_bitwise(field, params):
    n = 48
    flow = FIELDS[field]()
    whole, band = _pair(n, **params)
    dt = 0.25 / n
    for k in range(160):   # out and back: the band is rebuilt many times
        whole.advance(flow, k * dt, dt)
        band.advance(flow, k * dt, dt)
        assert np.array_equal(whole.phi, band.phi), f"phi differs at step {k + 1}"
    assert whole.diagnostics()["band_rebuilds"] == band.diagnostics()["band_rebuilds"] > 5
    assert whole._band_nodes is None and band._band_nodes is not None
    # Evaluated on the band only: the last stage's node arrays hold NaN off the band.
    un, _ = band._band_nodes.pairs[band._band_nodes.turn]
    assert 0 < np.isnan(un).sum() < un.size
    if field != "separable":
        # corners, or x and y faces, of the (n + 1)^2 level-set nodes
        whole = (n + 2) ** 2 if flow.has_stream_function else 2 * (n + 1) * (n + 2)
        assert 0 < band._band_nodes.band.points < 0.75 * whole


def test_band_speed_is_the_largest_velocity_of_the_rows():
    rng = np.random.default_rng(3)
    ny, nx = 7, 9
    u, v = rng.normal(size=(ny, nx + 1)), rng.normal(size=(ny + 1, nx))
    un, vn = 0.5 * (u[:, 1:] + u[:, :-1]), 0.5 * (v[1:, :] + v[:-1, :])
    rows = np.array([[1, 2, 5], [1, 7, 9], [4, 0, 3]], dtype=np.int64)
    ref = max(np.abs(u[1, 2:6]).max(), np.abs(u[1, 7:10]).max(), np.abs(u[4, 0:4]).max(),
              np.abs(v[1:3, 2:5]).max(), np.abs(v[1:3, 7:9]).max(), np.abs(v[4:6, 0:3]).max(),
              np.abs(un[1, 2:5]).max(), np.abs(un[1, 7:9]).max(), np.abs(un[4, 0:3]).max(),
              np.abs(vn[1, 2:5]).max(), np.abs(vn[1, 7:9]).max(), np.abs(vn[4, 0:3]).max())
    assert bv.band_speed(u, v, un, vn, rows) == ref
    got_un, got_vn = np.full((ny, nx), np.nan), np.full((ny, nx), np.nan)
    assert bv.node_velocities(u, v, rows, got_un, got_vn) == ref
    mask = ~np.isnan(got_un)
    assert mask.sum() == 3 + 2 + 3 and np.array_equal(got_un[mask], un[mask]) and np.array_equal(got_vn[mask], vn[mask])


def test_other_forms_and_declared_fields_keep_the_whole_grid():
    grid = flows.Grid.square(24)
    for params in ({"narrow_band": False}, {"form": "conservative"}, {"scheme": "upwind1"},
                   {"node_velocity": "exact"}):
        trk = get_tracker("levelset")(grid, **params)
        trk.initialize(flows.Circle((0.5, 0.7), 0.2))
        trk.advance(Swirl(), 0.0, 0.01)
        assert trk._band_nodes is None, params
    for flow in (flows.DeformingVortex(), flows.ReversingShear(1.0)):
        trk = get_tracker("levelset")(grid)
        trk.initialize(flows.Circle((0.5, 0.7), 0.2))
        trk.advance(flow, 0.0, 0.01)
        assert trk._band_nodes is None, flow


def test_a_stream_function_of_another_dtype_takes_the_whole_grid():
    class Psi32(Swirl):
        def stream_function(self, x, y, t=0.0):
            return super().stream_function(x, y, t).astype(np.float32)

    whole, band = _pair(24)
    flow = Psi32()
    for k in range(10):
        whole.advance(flow, k * 0.01, 0.01)
        band.advance(flow, k * 0.01, 0.01)
    assert band._band_refused is flow and np.array_equal(whole.phi, band.phi)

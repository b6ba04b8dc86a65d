"""Per-agent trajectory histories: identity tracking, the newcomer rule, no leaks."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_mqlc.intent.history import AgentHistories, AgentHistory


def states(*rows):
    """positions, velocities from (x, y, vx, vy) rows."""
    arr = np.array(rows, dtype=float).reshape(-1, 4)
    return arr[:, :2], arr[:, 2:]


def test_newcomer_is_back_extrapolated_from_its_current_state():
    h = AgentHistory(history_length=3, dt=1.0)
    pos, vel = states((100.0, 4.0, 20.0, 1.0))
    h.update(0, ["a"], pos, vel)
    np.testing.assert_allclose(h.history(["a"])[:, 0], [[60.0, 2.0], [80.0, 3.0], [100.0, 4.0]])
    assert h.known_frames("a") == 1


def test_dt_scales_the_back_extrapolation():
    h = AgentHistory(history_length=2, dt=0.5)
    h.update(0, ["a"], *states((10.0, 0.0, 4.0, 0.0)))
    np.testing.assert_allclose(h.history(["a"])[:, 0, 0], [8.0, 10.0])


def test_identity_tracking_when_vehicles_enter_and_leave():
    h = AgentHistory(history_length=3)
    h.update(0, ["a", "b"], *states((0, 0, 10, 0), (50, 4, 20, 0)))
    h.update(1, ["b", "a"], *states((70, 4, 20, 0), (11, 0, 10, 0)))  # order changes: identity, not row
    h.update(2, ["a", "c"], *states((23, 0, 12, 0), (200, 8, 30, 0)))  # b leaves, c enters
    hist = h.history(["a", "c"])
    np.testing.assert_allclose(hist[:, 0, 0], [0.0, 11.0, 23.0])  # a: three real frames
    np.testing.assert_allclose(hist[:, 1, 0], [140.0, 170.0, 200.0])  # c: newcomer rule
    assert "b" not in h
    with pytest.raises(KeyError):
        h.history(["b"])


def test_partial_history_fills_from_the_oldest_known_frame():
    h = AgentHistory(history_length=4)
    h.update(0, ["a"], *states((0, 0, 10, 0)))
    h.update(1, ["a"], *states((12, 0, 14, 0)))
    hist = h.history(["a"])[:, 0, 0]
    np.testing.assert_allclose(hist, [-20.0, -10.0, 0.0, 12.0])  # filled with v at step 0 (10 m/s)


def test_a_vehicle_that_comes_back_is_a_newcomer_again():
    h = AgentHistory(history_length=3)
    h.update(0, ["a"], *states((0, 0, 10, 0)))
    h.update(1, [], *states())
    h.update(2, ["a"], *states((25, 0, 10, 0)))
    np.testing.assert_allclose(h.history(["a"])[:, 0, 0], [5.0, 15.0, 25.0])
    assert h.known_frames("a") == 1


def test_history_keeps_only_t_p_frames():
    h = AgentHistory(history_length=3)
    for t in range(6):
        h.update(t, ["a"], *states((10.0 * t, 0, 10, 0)))
    np.testing.assert_allclose(h.history(["a"])[:, 0, 0], [30.0, 40.0, 50.0])
    assert h.known_frames("a") == 3


def test_observing_the_same_step_twice_replaces_the_frame():
    h = AgentHistory(history_length=3)
    h.update(0, ["a"], *states((0, 0, 10, 0)))
    h.update(1, ["a"], *states((10, 0, 10, 0)))
    h.update(1, ["a"], *states((10, 0, 10, 0)))
    assert h.known_frames("a") == 2


def test_skipped_step_breaks_the_runs():
    h = AgentHistory(history_length=3)
    h.update(0, ["a"], *states((0, 0, 10, 0)))
    h.update(2, ["a"], *states((20, 0, 10, 0)))
    assert h.known_frames("a") == 1


def test_no_leak_across_resets():
    h = AgentHistory(history_length=3)
    h.update(0, ["a"], *states((0, 0, 10, 0)))
    h.update(1, ["a"], *states((10, 0, 10, 0)))
    h.clear()
    assert len(h) == 0
    h.update(0, ["a"], *states((500, 0, 30, 0)))
    np.testing.assert_allclose(h.history(["a"])[:, 0, 0], [440.0, 470.0, 500.0])
    # an earlier step than the last one also starts a new episode
    h.update(1, ["a"], *states((530, 0, 30, 0)))
    h.update(0, ["a"], *states((0, 0, 10, 0)))
    assert h.known_frames("a") == 1


def test_no_leak_between_agents():
    hs = AgentHistories(agents=2, history_length=3)
    hs[0].update(0, ["x"], *states((0, 0, 10, 0)))
    hs[0].update(1, ["x"], *states((8, 0, 10, 0)))
    hs[1].update(0, [], *states())
    hs[1].update(1, ["x"], *states((8, 0, 10, 0)))  # agent 1 first sees x now: a newcomer for it
    assert hs[0].known_frames("x") == 2 and hs[1].known_frames("x") == 1
    np.testing.assert_allclose(hs[0].history(["x"])[:, 0, 0], [-10.0, 0.0, 8.0])
    np.testing.assert_allclose(hs[1].history(["x"])[:, 0, 0], [-12.0, -2.0, 8.0])
    hs.clear()
    assert len(hs[0]) == len(hs[1]) == 0


def test_bad_arguments():
    with pytest.raises(ValueError, match="history_length"):
        AgentHistory(history_length=0)
    with pytest.raises(ValueError, match="dt"):
        AgentHistory(dt=0.0)
    with pytest.raises(ValueError, match="disagree"):
        AgentHistory().update(0, ["a", "b"], np.zeros((1, 2)), np.zeros((1, 2)))

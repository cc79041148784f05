"""hapf.Policy: trained once, its rollouts are plan's rows; its field is the
safe class u = P(p) k with every gain positive."""

import numpy as np
import pytest

import hapf
from conftest import SMOKE, comparable


@pytest.mark.parametrize("method", ["harmonic", "offline"])
def test_rollout_equals_plan_for_thesis_policies(method):
    sweep = hapf.Sweep.load(SMOKE)
    config = sweep.configs(method)[-1]
    policy = hapf.Policy.train(SMOKE, method, seed=1, config=config)
    assert (policy.method, policy.config, policy.seed) == (method, config, 1)
    for start in sweep.starts:
        r = policy.rollout(start)
        p = hapf.plan(SMOKE, method, start, seed=1, config=config)
        assert comparable(r.row) == comparable(p.row)
        np.testing.assert_array_equal(r.path, p.path)
        np.testing.assert_array_equal(r.times, p.times)
    if method == "offline":
        assert policy.train_s > 0 and r.train_s == policy.train_s
    else:
        assert np.isnan(policy.train_s)


# Every policy beyond the thesis's two, from the registry: a method given a
# role there and not trained by hapf.Policy fails here.
@pytest.mark.parametrize("method", [m for m in hapf.POLICY_METHODS if m not in ("harmonic", "offline")])
def test_rollout_equals_plan_for_beyond_policies(beyond, method):
    sweep, _ = beyond
    policy = hapf.Policy.train(sweep, method)
    for start in hapf.Sweep.load(sweep).starts:
        assert comparable(policy.rollout(start).row) == comparable(hapf.plan(sweep, method, start).row)


def test_field_is_the_safe_class_with_positive_gains(beyond):
    sweep, _ = beyond
    policy = hapf.Policy.train(sweep, "ceiling")
    ws = policy.workspace
    xs = np.linspace(-5.2, 5.2, 41)
    pts = np.array([(x, y) for x in xs for y in xs])
    u, k = policy.velocity(pts), policy.gains(pts)
    free = ws.clearance(pts) > 0
    assert u.shape == (len(pts), 2) and k.shape == (len(pts), len(ws.obstacles) + 1)
    assert np.isnan(u[~free]).all() and np.isnan(k[~free]).all()
    ok = free & np.isfinite(u).all(axis=1)
    assert ok.sum() > 0.8 * free.sum()
    assert (k[ok] > 0).all(), "every gain is positive: the field is safe (DESIGN.md section 4)"
    # Away from the goal the field points downhill of the critic T.
    v = policy.value(pts)
    assert np.isfinite(v[ok]).all() and (v[ok] >= -1e-9).all()
    g = np.array(policy.goal)
    assert policy.value([g])[0] == pytest.approx(0.0, abs=1e-6)


def test_the_policies_are_the_methods_with_a_role_and_the_others_are_refused():
    # The registry's methods with a role in the gap decomposition.
    assert hapf.POLICY_METHODS == ["harmonic", "offline", "ceiling", "energy", "roadmap"]
    others = [m for m in hapf.METHODS if m not in hapf.POLICY_METHODS]
    assert {"online", "rrt_star", "prm_star", "optimal"} <= set(others)
    for m in others:
        with pytest.raises(ValueError, match=f"method: {m} has no fixed policy to train; the policies are harmonic, offline, ceiling, energy, roadmap"):
            hapf.Policy.train(SMOKE, m)


def test_circulation_weights_come_with_the_circulation_class(beyond):
    # ceiling's default circulation W = 3e7 puts the vortex columns in its
    # class; energy's default 0 and offline leave them out.
    sweep, _ = beyond
    pts = np.array([[-4.0, 0.0], [4.0, -4.0], [0.0, 4.5], [-2.0, 0.5]])  # the last one is inside an obstacle
    ceiling = hapf.Policy.train(sweep, "ceiling")
    assert ceiling.circulation
    w, k = ceiling.weights(pts), ceiling.gains(pts)
    assert w.shape == k.shape == (len(pts), len(ceiling.workspace.obstacles) + 1)
    assert np.isnan(w[3]).all() and np.isfinite(w[:3]).all() and (k[:3] > 0).all()
    assert np.abs(w[:3]).max() > 0, "a circulation policy turns the flow somewhere"
    energy = hapf.Policy.train(sweep, "energy")
    assert not energy.circulation and energy.weights(pts) is None

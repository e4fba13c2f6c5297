"""The 1 kHz controller and the planner under fuzzed input (hypothesis): random, NaN,
infinite and huge plans, joint states, periods, targets. The controller's every command stays
finite and inside the velocity, acceleration and jerk limits; on e-stop it is stopping from the
next cycle and at zero within its stop-time bound; the planner answers every request (a
refusal with its reason, or a finite plan inside the joint and velocity limits)."""

import metrics
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fruitpack import _core, paths
from fruitpack.motion import make_motion_planner

KIN = _core.RobotKinematics.from_file(str(paths.URDF_PATH))
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
PERIOD = 0.001
FUZZ = settings(
    max_examples=60, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow]
)


def limits():
    from fruitpack.robot.params import load_robot_params

    p = load_robot_params()
    lim = _core.ControllerLimits()
    lim.position_min, lim.position_max = np.array(KIN.lower_limits), np.array(KIN.upper_limits)
    lim.velocity_max = np.array(KIN.velocity_limits)
    lim.acceleration_max, lim.jerk_max = np.asarray(p.acceleration_max, float), np.asarray(p.jerk_max, float)
    return lim


LIM = limits()

wild = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.floats(-5.0, 5.0), st.sampled_from([0.0, 1e6, -1e6, 1e300])
)
vector = st.lists(wild, min_size=7, max_size=7).map(np.array)
mild_vector = st.lists(st.floats(-3.0, 3.0), min_size=7, max_size=7).map(np.array)


class LimitCheck:
    def __init__(self):
        self.v, self.a = np.zeros(7), np.zeros(7)
        self.worst = 0.0  # largest ratio to a limit

    def __call__(self, v):
        assert np.all(np.isfinite(v)), v
        a = (v - self.v) / PERIOD
        j = (a - self.a) / PERIOD
        ratio = max(
            np.max(np.abs(v) / LIM.velocity_max),
            np.max(np.abs(a) / LIM.acceleration_max),
            np.max(np.abs(j) / LIM.jerk_max),
        )
        self.worst = max(self.worst, ratio)
        assert ratio <= 1.0 + 1e-6, (v, a, j)
        self.v, self.a = v, a


@st.composite
def plans(draw):
    """Half well-formed (Euler-consistent states, a valid dt and scaling: the controller must
    take them and track them under fuzzed joint states), half broken in one or more ways."""
    well_formed = draw(st.booleans())
    knots = draw(st.integers(1 if well_formed else 0, 25))
    start = READY + draw(mild_vector) * 0.05
    controls = [draw(mild_vector if well_formed else vector) for _ in range(knots)]
    states = [start]
    consistent = well_formed or draw(st.booleans())
    for u in controls:
        states.append(states[-1] + 0.05 * u if consistent else draw(vector))
    gains = [g * np.eye(7) for g in draw(st.lists(st.sampled_from([-2.0, 0.0, -20.0]), min_size=knots, max_size=knots))]
    dt, scaling = 0.05, draw(st.sampled_from([1.0, 0.5, 0.1]))
    if not well_formed:
        if draw(st.booleans()) and states:  # sizes that do not fit
            states = states[:-1]
        gains = [
            draw(st.sampled_from([-2.0, np.nan, 1e9])) * np.eye(7)
            for _ in range(draw(st.sampled_from([0, knots, max(knots - 1, 0)])))
        ]
        dt = draw(st.sampled_from([0.05, 0.0, -0.05, np.nan, 1e-9, 1e6]))
        scaling = draw(st.sampled_from([1.0, 0.0, -1.0, 2.0, np.nan]))
    return states, controls, gains, dt, scaling


@FUZZ
@given(
    plan=plans(),
    joint_states=st.lists(st.one_of(st.none(), vector), min_size=150, max_size=150),
    periods=st.lists(st.sampled_from([PERIOD, PERIOD, PERIOD, np.nan, np.inf, -1.0, 0.0]), min_size=150, max_size=150),
)
def test_fuzzed_plans_and_joint_states_never_give_a_non_finite_or_over_limit_command(plan, joint_states, periods):
    c = _core.JointVelocityController(LIM)
    states, controls, gains, dt, scaling = plan
    why = c.start(states, controls, gains, dt, 0.0, scaling)
    if (
        states
        and len(states) == len(controls) + 1
        and controls
        and np.isfinite(dt)
        and dt > 0
        and 0 < scaling <= 1
        and all(np.all(np.isfinite(x)) for x in states + controls + gains)
        and len(gains) in (0, len(controls))
    ):
        assert why == "", why
    else:
        assert why != "" and c.mode != "tracking", why
    check, q = LimitCheck(), READY.copy()
    for k, (fuzzed, period) in enumerate(zip(joint_states, periods)):
        v = c.update(k * PERIOD, q if fuzzed is None else fuzzed, period)
        check(v)
        q = q + PERIOD * v  # the ideal arm under the command
    assert np.all(np.isfinite(q))


@FUZZ
@given(seed=st.integers(0, 10_000), tracked=st.integers(1, 900))
def test_on_estop_the_ramp_starts_in_the_next_cycle_and_ends_within_the_stop_bound(seed, tracked):
    rng = np.random.default_rng(seed)
    controls = [rng.normal(0.0, 1.0, 7) for _ in range(30)]
    states = [READY]
    for u in controls:
        states.append(states[-1] + 0.05 * u)
    c = _core.JointVelocityController(LIM)
    assert c.start(states, controls, [-2.0 * np.eye(7)] * 30, 0.05, 0.0) == ""
    check, q, t = LimitCheck(), READY.copy(), 0.0
    for _ in range(tracked):
        v = c.update(t, q, PERIOD)
        check(v)
        q, t = q + PERIOD * v, t + PERIOD
    c.stop("e-stop")
    q_stop = q.copy()
    # SPEC: per joint |v| / a_max + a_max / j_max + 2 ms, from the speed when the stop came
    spec_bound = float(np.max(np.abs(check.v) / LIM.acceleration_max + LIM.acceleration_max / LIM.jerk_max)) + 0.002
    bound = c.stop_time_bound()
    assert bound <= spec_bound + 1e-9, (bound, spec_bound)
    assert c.mode in ("stopping", "idle")
    elapsed = 0.0
    for _ in range(int(bound / PERIOD) + 2):
        v = c.update(t, q, PERIOD)
        check(v)
        elapsed += PERIOD
        q, t = q + PERIOD * v, t + PERIOD
        if not np.any(v):
            break
    assert not np.any(v), f"still moving {elapsed:.3f} s after the e-stop (bound {bound:.3f} s): {v}"
    # the zero command takes over at the start of its period: at rest one period before `elapsed`
    stop_time = elapsed - PERIOD
    assert stop_time <= spec_bound, (stop_time, spec_bound)
    metrics.worst("stop time after an e-stop", 1e3 * stop_time, "ms", f"SPEC bound {1e3 * spec_bound:.1f} ms")
    travel = np.linalg.norm(KIN.forward(q)[:3, 3] - KIN.forward(q_stop)[:3, 3])
    metrics.worst("stop distance after an e-stop", 1e3 * travel, "mm", "TCP, from the e-stop to rest")


@pytest.fixture(scope="module")
def planner():
    return make_motion_planner()


pose_entry = st.one_of(st.floats(-1.0, 1.0), st.sampled_from([np.nan, np.inf, 1e6, 0.0]))


@st.composite
def targets(draw):
    kind = draw(st.sampled_from(["rotation", "garbage", "far"]))
    T = np.eye(4)
    if kind == "garbage":
        T[:3, :] = np.array([draw(pose_entry) for _ in range(12)]).reshape(3, 4)
    else:
        axis = np.array([draw(st.floats(-1, 1)) for _ in range(3)]) + [0, 0, 1e-3]
        angle = draw(st.floats(-np.pi, np.pi))
        axis /= np.linalg.norm(axis)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        T[:3, :3] = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
        scale = 1e4 if kind == "far" else 0.8
        T[:3, 3] = [draw(st.floats(-scale, scale)) for _ in range(3)]
    return T


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(q=st.one_of(vector, mild_vector), target=targets(), kind=st.sampled_from(["viewpoint", "grasp"]))
def test_the_planner_refuses_or_plans_within_the_limits_for_any_request(planner, q, target, kind):
    try:
        plan = getattr(planner, kind)(q, target)
    except (ValueError, RuntimeError) as err:  # a clear refusal, not a crash
        assert str(err)
        return
    lo, hi = np.array(KIN.lower_limits), np.array(KIN.upper_limits)
    outside = not np.all(np.isfinite(q)) or np.any(q < lo - 0.01) or np.any(q > hi + 0.01)
    if outside:  # no state of the arm: refused
        assert not plan["feasible"] and plan["reason"], plan
        return
    if not plan["feasible"]:
        assert plan["reason"], plan
        return
    states, controls = np.array(plan["states"]), np.array(plan["controls"])
    assert np.all(np.isfinite(states)) and np.all(np.isfinite(controls))
    assert np.allclose(states[0], q)
    assert np.all(states[1:] >= lo - 0.01) and np.all(states[1:] <= hi + 0.01)
    assert np.all(np.abs(controls) <= np.array(KIN.velocity_limits) + 1e-9)

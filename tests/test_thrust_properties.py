"""Property tests of thrust curves: any valid table integrates to its impulse, exactly."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from miclic import ThrustCurve

tables = st.lists(st.tuples(st.floats(0.001, 1.0), st.floats(0.0, 5e4)), min_size=2, max_size=12).map(
    lambda steps: [(float(np.sum([d for d, _ in steps[: k + 1]])), f) for k, (_, f) in enumerate(steps)])


@settings(max_examples=60, deadline=None)
@given(tables.filter(lambda pts: sum(f for _, f in pts) > 1.0))
def test_impulse_is_the_integral_of_thrust(points):
    tc = ThrustCurve.table(points)
    t = np.linspace(tc.times_s[0], tc.times_s[-1], 4001)
    f = np.array([tc.thrust_at(x) for x in t])
    numeric = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))
    # the trapezoid rule is exact on grid cells without a breakpoint; each cell with one errs by
    # at most (max thrust) x (cell width)
    bound = len(points) * max(tc.thrust_N) * (t[1] - t[0]) + 1e-9
    assert abs(numeric - tc.total_impulse_Ns) <= bound
    assert abs(tc.impulse_at(tc.times_s[-1]) - tc.total_impulse_Ns) <= 1e-9 * tc.total_impulse_Ns
    # the impulse grows monotonically and the burnout is inside the table
    imp = [tc.impulse_at(x) for x in t[::1000]]
    assert all(b >= a - 1e-9 for a, b in zip(imp, imp[1:]))
    assert tc.times_s[0] <= tc.burnout_time_s <= tc.times_s[-1]
    assert tc.thrust_at(tc.times_s[-1] + 1e-9) == 0.0

"""Time loop of the Exudyn reference: chunks between thrust breakpoints, located deployment events.

The generalized-alpha solver runs from one stop to the next (`ExudynModel.mbs`, fixed step
`dt`). A post-step user function looks at every accepted state: it closes the step in the energy
ledger (`ledger.Ledger`), updates the arresting rope's s_max and checks its break, records the
outputs of docs/MODEL.md section 11 (`recorder.Recorder`), and stops the solver when the tail is
l_s from P (deployment), the rope breaks, the rocket's base or nose reaches the ground (impact,
with end = "impact"), the line lies still after the impact (end = "rest"), a state leaves the divergence
bounds of miclic.bounds, or Exudyn's adaptive step has left the time grid (a Newton failure halves
the step; the run restarts there and finishes the step on the grid, so history samples and the rest
test stay on the grid). A deployment is
then located inside the step by three secant iterations on |r_tail - P| = l_s, each integrating
one step from the saved start of the step; the segment is added there (input at the tail,
pointing to P, moving with the tail), the system is re-assembled and the rest of the step is
integrated, so the time grid is kept. Thrust breakpoints are chunk ends, so they are step
boundaries. After a break the solver restarts from the same state with the rope gone.

Model version 5 (docs/MODEL.md 4, 5):
- Continuous pay-out: the deployment event is the conversion of the paying-out piece, located in
  the same way (d = |r_tail - P| = l_s): segment n+1 gets its input at the tail, its axis -e (from
  the tail to P) and the angular velocity e x (v_perp / d), i.e. exactly the piece's motion, and
  the new piece (length 0) keeps the old piece's e as its direction. The ledger adds nothing there.
- The arresting rope's changes of branch are events located the same way (secant iterations on a
  crossing function, each integrating from the saved start of the step): the stretch s reaching
  s_max (back on the loading line) or s_max (1 - e_a) (slack), the largest stretch on the loading
  line (ds/dt = 0: the located state is accepted, so s_max is updated there) and the break load
  (the rope breaks at the located state). The rope's s_max inside a step is that of its start, as
  before; a step is split wherever the tension law changes its branch. Only with the continuous
  pay-out: the discrete one keeps version 4's rope, sampled at step ends, as the TMM kernel does.
- The state that ends a chunk at a thrust breakpoint is solved with the thrust's left limit, so
  every peak sampled there (tension, tail acceleration) already sees the left limit; the chunk
  after it restarts with the right limit and is sampled again (the burnout instant's left limit
  counts as powered).

The project's additions (MODEL.md 15): the brake's changes of law are located like the rope's (its start
at s = F_b / k_a and end at L_b + F_b / k_a on the loading line, its slack at s_p(s_max), the largest stretch,
the return to s_max, the break load); end = "landed" records landed_time_s where the explosive section,
after the impact, begins to lie low and still at every grid point for the landing hold (`_landed_end`) and
stops the hold and the detonation delay later.
"""

from __future__ import annotations

import logging
import math
import time

import exudyn as exu
import numpy as np

import miclic
import miclic.bounds

from .ledger import Ledger, kinetic_energy, mechanical_energy
from .loads import REF, brake_kinks, piece_of, rope_tension, slack_stretch
from .model import ExudynModel, body_state
from .recorder import Recorder
from .settings import ExudynSettings, simulation_settings

log = logging.getLogger(__name__)
_EPS_T = 1e-9  # s, time comparison tolerance
_EPS_EVENT = 1e-9  # m, m/s: a located rope event's function is within this of 0, so it does not fire again
_EPS_DEPLOY = 1e-12  # m


class SolverFailed(RuntimeError):
    """Generalized-alpha failed at every spectral radius tried."""


class Driver:
    def __init__(self, scenario: miclic.Scenario, settings: ExudynSettings, history: bool, rocket_start=None):
        self.sc = scenario
        self.settings = settings
        self.dt = settings.step(scenario.kind)
        self.model = ExudynModel(scenario, rocket_start)
        self.ledger = Ledger() if scenario.kind == "miclic" else None
        self.final = None  # (t, X, V) of the last accepted state
        self.ledger_states = [None, None]  # (ledger terms J, E J) at the accepted state before the last, and at the last
        self.rec = Recorder(scenario, self.model, history)
        self.event = None
        self.recording = True
        self.first_post = False
        self.prev = None  # (t, system state) of the last accepted state
        self.prev_xv = None  # (X, V) of the last accepted state
        self.quiet_at = math.nan  # s: a step end at which no event is checked (one located at the end)
        # (name, t) of the last located rope event: the step that starts there does not look for it again.
        # Three secant iterations leave its function within about 1e-6 of its change over the step, not always
        # within _EPS_EVENT (a peak's ds/dt of 1e-7 m/s, measured on baseline_case1_crosswind at 4.2448 s): that
        # start, read as before the event, found it again at the same state, for ever
        self.taken = (None, math.nan)
        self.solver = exu.MainSolverImplicitSecondOrder()
        self.n_steps = 0
        self.n_solves = 0
        self.stats = {"newton_iterations": 0, "jacobians": 0, "retries": 0, "deployments": 0, "regrids": 0,
                      "rope_events": 0}
        self.piece_end = math.inf
        self.bounds = miclic.bounds.divergence_bounds(scenario)
        self.diverged_reason = None  # (what, value, bound) when a run left a divergence bound

    # -- set-up --------------------------------------------------------------------------------
    def build(self):
        m = self.model
        if self.sc.kind == "pinned_chain":
            # every rod along e at initial_angle_deg from the downward vertical, the straight line
            # turning about +y at Omega: velocities Omega y x r, angular velocity the part of Omega y
            # perpendicular to e (MODEL.md 13)
            l = m.p.ls
            th0, om = math.radians(self.sc.chain.initial_angle_deg), self.sc.chain.turn_rate
            e = np.array([math.sin(th0), -math.cos(th0), 0.0])
            wy = om * np.array([0.0, 1.0, 0.0])
            w = wy - (wy @ e) * e
            for k in range(m.p.n_total):
                c = (k + 0.5) * l * e
                m.add_segment(*body_state(c, e, np.cross(wy, c), w))
        m.finish_loads()
        m.mbs.Assemble()
        m.mbs.SetPostStepUserFunction(self._post_step)

    # -- solver calls --------------------------------------------------------------------------
    def _solve(self, t0: float, t1: float, nsteps: int, record: bool):
        """Integrate from the Initial configuration at t0 to t1 in nsteps steps (or to a stop)."""
        mbs = self.model.mbs
        self.model.chunk_start = t0
        self.piece_end = t1
        self.recording = record
        err = None
        for rho in (self.settings.spectral_radius, *self.settings.retry_radii):
            self.event = None
            self.first_post = True
            ss = simulation_settings(self.settings, rho)
            ss.timeIntegration.startTime = t0
            ss.timeIntegration.endTime = t1
            ss.timeIntegration.numberOfSteps = max(1, nsteps)
            ss.timeIntegration.minimumStepSize = min(1e-8, (t1 - t0) / nsteps * 1e-3)
            start_state = mbs.systemData.GetSystemState(exu.ConfigurationType.Initial)
            start_books = self._books()
            try:
                ok = self.solver.SolveSystem(mbs, ss)
            except Exception as exc:  # Exudyn raises on linear-solver failures
                ok, err = False, exc
            self.n_solves += 1
            self.stats["newton_iterations"] += self.solver.it.newtonStepsCount
            self.stats["jacobians"] += self.solver.it.newtonJacobiCount
            if ok:  # a state beyond the divergence bounds ends the run (the event), it is not retried
                return
            # Newton failed: the chunk again from its start at the next spectral radius (more damping)
            self.stats["retries"] += 1
            log.warning("generalized-alpha failed from t = %.6f s at spectral radius %.2f (%s)", t0, rho, err or "Newton")
            mbs.systemData.SetSystemState(start_state, exu.ConfigurationType.Initial)
            self._restore_books(start_books)
        self.event = None
        raise SolverFailed(f"generalized-alpha failed from t = {t0:.6f} s: {err}")

    def _books(self):
        """What a retried chunk must restore: the ledger, the rope's history, the recorder's peaks, events and
        history rows, and the driver's last accepted states."""
        m, rec = self.model, self.rec
        return (self.ledger.snapshot() if self.ledger else None, (m.rope.s_max, m.rope.broken, m.rope.break_time, m.rope.pending_break),
                (dict(rec.__dict__), len(rec.rows)),
                (self.prev, self.prev_xv, self.final, list(self.ledger_states), self.n_steps, self.diverged_reason))

    def _restore_books(self, books):
        led, rope, (rec, nrows), drv = books
        if self.ledger:
            self.ledger.restore(led)
        m = self.model
        m.rope.s_max, m.rope.broken, m.rope.break_time, m.rope.pending_break = rope
        rows = self.rec.rows
        del rows[nrows:]
        self.rec.__dict__.update(rec)
        self.rec.rows = rows
        self.prev, self.prev_xv, self.final, self.ledger_states, self.n_steps, self.diverged_reason = drv

    def _current_to_initial(self):
        sd = self.model.mbs.systemData
        sd.SetSystemState(sd.GetSystemState(exu.ConfigurationType.Current), exu.ConfigurationType.Initial)

    def _post_step(self, mbs, t):
        if not self.recording:
            return True
        m = self.model
        X, V, A = m.coords()
        fresh = self.prev is None or t > self.prev[0] + _EPS_T
        quiet = abs(t - self.quiet_at) <= _EPS_T
        if fresh and quiet:
            self.quiet_at = math.nan
        if fresh and not quiet and self.prev is not None and self.sc.kind == "miclic" and m.n < m.p.n_total:
            # past l_s by more than rounding (a crossing within 1e-12 m of the step's end is found from the
            # start of the next step, which the location then takes as the event state)
            if self.rec.tail_distance(X) > m.p.ls + _EPS_DEPLOY:
                self.event = ("deploy", t)
                return False
        if fresh and not quiet and not self.first_post and self.prev_xv is not None and self.sc.kind == "miclic":
            rope_event = self._rope_crossing(*self.prev_xv, X, V)
            if rope_event is not None:
                self.event = ("rope", t, rope_event)
                return False
        if not np.all(np.isfinite(X)) or not np.all(np.isfinite(V)):
            self.diverged_reason = ("non-finite state", math.nan, math.nan)
            self.event = ("diverged", t)
            return False
        first, self.first_post = self.first_post, False
        if not fresh and first and self.prev is not None and abs(t - self.prev[0]) <= _EPS_T:
            # the start of a chunk at a thrust breakpoint (or after a rope break): the same state with
            # the loads after it (right limit), as a solver that samples after its step would see it
            self.rec.record(t, X, V, A, replace=True, arrest_T=self._rope_update(t, X))
            if self.ledger:
                self.ledger.restart(t, m.powers(t, X, V))
            # the step's start from now on (after an event located at the start of a step: the new model's state)
            self.prev = (t, mbs.systemData.GetSystemState(exu.ConfigurationType.Current))
            self.prev_xv = (X, V)
            return True
        if not fresh:
            return True
        if self.prev is not None:
            self.n_steps += 1
        if self.ledger:
            P = m.powers(t, X, V)  # the loads of the step that ends here (rope history of its start)
            if first:  # the first state of a solve: t = 0 or a located deployment
                self.ledger.restart(t, P)
                if self.prev is None:
                    self.ledger.e0 = mechanical_energy(m.p, t, X, V, m.piece)
            else:
                self.ledger.advance(t, P)
            self.ledger_states = [self.ledger_states[1], (self.ledger.work.copy(), mechanical_energy(m.p, t, X, V, m.piece))]
        was_broken = m.rope.broken
        self.rec.record(t, X, V, A, arrest_T=self._rope_update(t, X))
        if self._out_of_bounds(t, X, V):
            self.event = ("diverged", t)
            return False
        self.prev = (t, mbs.systemData.GetSystemState(exu.ConfigurationType.Current))
        self.prev_xv = (X, V)
        self.final = (t, X, V)
        if self.rec.impact is not None and self.sc.integration.end == "impact":
            self.event = ("impact", t)
            return False
        if m.rope.broken and not was_broken:
            self.ledger.restart(t, m.powers(t, X, V))  # the next step starts without the rope
            self.event = ("break", t)
            return False
        if self.rec.impact is not None and self.sc.integration.end != "impact":
            k = t / self.dt
            on_grid = abs(k - round(k)) < 1e-6
            if self.sc.integration.end == "rest":
                if on_grid and kinetic_energy(m.p, t, X, V) < self.sc.integration.rest_energy:
                    self.event = ("rest", t)
                    return False
            elif on_grid and self._landed_end(t, X, V):  # end = "landed" (MODEL.md 15.3)
                self.event = ("landed", t)
                return False
        k = t / self.dt
        if not first and abs(k - round(k)) > 1e-6 and t < self.piece_end - _EPS_T:
            # Exudyn's adaptive step (a Newton failure halves the step) has left the time grid k dt
            # inside a piece: restart there, so that the next piece finishes the step on the grid
            self.stats["regrids"] += 1
            self.event = ("regrid", t)
            return False
        return True

    def _landed_end(self, t: float, X, V) -> bool:
        """end = "landed" at a grid point after the impact: the explosive section is still when every hinge
        point is at most landed_height above the ground and slower than landed_speed; it has landed once it
        has been still at every grid point for landed_hold (landed_time_s: when that stillness began). True
        at the first grid point at or after landed_time_s + landed_hold + detonation_delay, as the TMM kernel
        ends."""
        it, rec = self.sc.integration, self.rec
        if math.isnan(rec.landed_time):
            pts = rec.explosive_points(X, V)
            if pts is None:
                return False
            r, v = pts
            if float(r[:, 1].max()) <= it.landed_height and float(np.sqrt(np.einsum("ij,ij->i", v, v)).max()) < it.landed_speed:
                if math.isnan(rec.still_since):
                    rec.still_since = t
                if t >= rec.still_since + it.landed_hold - _EPS_T:
                    rec.landed_time = rec.still_since
            else:
                rec.still_since = math.nan
        return not math.isnan(rec.landed_time) and t >= rec.landed_time + it.landed_hold + it.detonation_delay - _EPS_T

    def _out_of_bounds(self, t: float, X, V) -> bool:
        """Whether the accepted state at t leaves a divergence bound of miclic.bounds (speed of the rocket
        or any hinge point, |f_1|, any ledger term or E, | |e| - 1 | of any axis); records which."""
        b, rec = self.bounds, self.rec
        speed, unit = rec.bound_quantities(X, V)
        checks = [("speed_mps", speed, b.speed_mps), ("unit_axis", unit, b.unit)]
        if not math.isnan(rec.last_tension):
            checks.append(("force_N", rec.last_tension, b.force_N))
        if self.ledger:
            checks.append(("energy_J", max(float(np.max(np.abs(self.ledger.work))), abs(self.ledger_states[1][1])),
                           b.energy_J))
        else:
            checks.append(("energy_J", abs(rec.energy(X, V)), b.energy_J))
        for what, value, bound in checks:
            if not value <= bound:
                self.diverged_reason = (what, value, bound)
                log.warning("run diverged at t = %.6f s: %s = %.6g beyond the bound %.6g", t, what, value, bound)
                return True
        return False

    def _rope_update(self, t: float, X) -> float:
        """After an accepted state: the rope's tension there (N; NaN before full deployment or without
        a rope), then its s_max update and break check (MODEL.md section 4)."""
        m = self.model
        if self.sc.kind != "miclic" or m.n < m.p.n_total or not m.p.arrest:
            return math.nan
        return m.rope.update(m.p, self.rec.tail_distance(X), t)

    # -- time grid -----------------------------------------------------------------------------
    def _pieces(self, t: float, target: float):
        """(t0, t1, nsteps) pieces from t to target on the grid k dt (partial steps at the ends)."""
        dt = self.dt
        out = []
        k = t / dt
        if abs(k - round(k)) > 1e-6:  # off grid after an event: finish the step first
            g = min(math.ceil(k) * dt, target)
            out.append((t, g, 1))
            t = g
        nfull = int(math.floor((target - t) / dt + 1e-6))
        if nfull > 0:
            t1 = t + nfull * dt
            if abs(t1 - target) < _EPS_T:
                t1 = target
            out.append((t, t1, nfull))
            t = t1
        if target - t > _EPS_T:
            out.append((t, target, 1))
        return out

    def _advance(self, t: float, target: float) -> float:
        """Integrate from t towards target; returns the time reached (earlier at an event)."""
        for t0, t1, n in self._pieces(t, target):
            self._solve(t0, t1, n, record=True)
            if self.event is not None:
                return self.event[1]
            self._current_to_initial()
        return target

    # -- located events -------------------------------------------------------------------------
    def _stretch(self, X, V):
        """The rope's stretch s = |r_tail - P| - L_slack (m) and its rate ds/dt = e . v_tail (m/s)."""
        r, v = self.rec.tail_point(X, V)
        d = float(math.sqrt(float(r @ r)))
        return d - self.model.p.slack, (float(r @ v) / d if d > 0.0 else 0.0)

    def _rope_crossing(self, Xa, Va, Xb, Vb):
        """The earliest change of branch of the arresting rope inside the step from the accepted state (Xa, Va)
        to (Xb, Vb) (MODEL.md 5, version 5), as (name, crossing function of (X, V)), or None. The functions
        use the rope's s_max of the step's start (the one the step's loads used). The discrete pay-out
        keeps version 4's rope, checked at step ends only, as the TMM kernel does (so its numbers stay)."""
        m = self.model
        p, rope = m.p, m.rope
        if m.n < p.n_total or not p.arrest or rope.broken or not p.continuous:
            return None
        s_max = rope.s_max
        (sa, va), (sb, vb) = self._stretch(Xa, Va), self._stretch(Xb, Vb)
        tol = _EPS_EVENT
        cands = []

        def stretch_at(level):
            return lambda X, V: self._stretch(X, V)[0] - level

        # back on the loading line (or out of the slack before the first loading: s_max = 0)
        if sa - s_max < -tol and sb - s_max > tol:
            cands.append(("rope_loading", sa - s_max, sb - s_max, stretch_at(s_max)))
        # onto or off the slack part, at s_max (1 - e_a) (the brake: at what it has paid out, s_p(s_max))
        lo = slack_stretch(p, s_max)
        if s_max > 0.0 and ((sa - lo < -tol and sb - lo > tol) or (sa - lo > tol and sb - lo < -tol)):
            cands.append(("rope_slack", sa - lo, sb - lo, stretch_at(lo)))
        # the largest stretch on the loading line: ds/dt = 0 (the state there updates s_max)
        if sa >= s_max - tol and va > tol and vb < -tol:
            cands.append(("rope_peak", va, vb, lambda X, V: self._stretch(X, V)[1]))
        # the brake's changes of law on its loading line (MODEL.md 15.2): it starts to pay out at F_b / k_a and
        # stops at L_b + F_b / k_a (stretching past s_max: the loading line, where s_p follows s)
        for j, kink in enumerate(brake_kinks(p)):
            if kink > s_max + tol and sa - kink < -tol and sb - kink > tol:
                cands.append((("brake_start", "brake_end")[j], sa - kink, sb - kink, stretch_at(kink)))
        # the break load
        if p.break_load > 0.0:
            ga, gb = rope_tension(p, sa, s_max) - p.break_load, rope_tension(p, sb, s_max) - p.break_load
            if gb > 0.0:
                cands.append(("rope_break", ga, gb, lambda X, V: rope_tension(p, self._stretch(X, V)[0], s_max)
                              - p.break_load))
        name_taken, t_taken = self.taken
        if self.prev is not None and abs(self.prev[0] - t_taken) <= _EPS_T:
            cands = [c for c in cands if c[0] != name_taken]
        if not cands:
            return None
        # the earliest by linear interpolation of each function over the step
        name, _, _, fn = min(cands, key=lambda c: c[1] / (c[1] - c[2]) if c[1] != c[2] else 1.0)
        return name, fn

    def _locate(self, fn, t_end: float) -> float:
        """Three secant iterations on fn(X, V) = 0 between the saved start of the step (self.prev) and the state
        at t_end (Current), each integrating one step from the start; returns the located time, the Current
        configuration holding its state (a secant estimate outside [0, h] is clipped to it; one within 1e-6 h of the
        start gives the start state); None where it is within 1e-6 h of the end (Initial: the start again)."""
        m = self.model
        X, V, _ = m.coords()
        f1 = fn(X, V)
        t_a, state_a = self.prev
        mbs = m.mbs
        mbs.systemData.SetSystemState(state_a, exu.ConfigurationType.Initial)
        Xa, Va, _ = m.coords(exu.ConfigurationType.Initial)
        f0 = fn(Xa, Va)
        x0, x1 = 0.0, t_end - t_a
        h = x1
        for _ in range(3):  # secant iterations
            tau = x1 - f1 * (x1 - x0) / (f1 - f0) if f1 != f0 else x1
            tau = min(max(tau, 0.0), h)
            if tau < 1e-6 * h:
                # at the start of the step (within 1e-6 of it: the tail within about 1e-9 m of the crossing).
                # A step that short makes Newton fail on the index-3 system (measured: 1e-12 s at dt 1e-3 s),
                # so the start state is the event state
                mbs.systemData.SetSystemState(state_a, exu.ConfigurationType.Current)
                return t_a
            if tau > (1.0 - 1e-6) * h:
                # at the end of the step: the step is accepted as it is and the event taken from the start of
                # the next one (the same reason: no remaining step of a vanishing size)
                mbs.systemData.SetSystemState(state_a, exu.ConfigurationType.Initial)
                return None
            mbs.systemData.SetSystemState(state_a, exu.ConfigurationType.Initial)
            self._solve(t_a, t_a + tau, 1, record=False)
            Xc, Vc, _ = m.coords()
            x0, f0, x1, f1 = x1, f1, tau, fn(Xc, Vc)
        return t_a + x1

    def _rope_event(self, t_end: float, name: str, fn) -> float:
        """Locate a change of the rope's branch inside the step ending at t_end and make its state the start of
        the rest of the step (a break: the rope breaks there); returns its time."""
        m = self.model
        t_e = self._locate(fn, t_end)
        if t_e is None:
            return None
        self.taken = (name, t_e)
        X, V, _ = m.coords()
        self.ledger.advance(t_e, m.powers(t_e, X, V))  # the substep up to the event
        if name == "rope_break":
            m.rope.pending_break = True
        self._current_to_initial()
        self.stats["rope_events"] += 1
        return t_e

    # -- deployment ----------------------------------------------------------------------------
    def _deploy(self, t_end: float):
        m, rec = self.model, self.rec
        ls = m.p.ls
        mbs = m.mbs
        t_e = self._locate(lambda X, V: rec.tail_distance(X) - ls, t_end)  # |r_tail - P| = l_s
        if t_e is None:
            return None
        # add the segment at the event state
        sd = mbs.systemData
        state = sd.GetSystemState(exu.ConfigurationType.Current)
        X, V, _ = m.coords()
        self.ledger.advance(t_e, m.powers(t_e, X, V))  # the substep up to the deployment, old model
        r_t, v_t = rec.tail_point(X, V)
        if m.p.continuous:
            # the conversion (MODEL.md 4): the piece becomes segment n+1 with its own motion, input at the tail,
            # axis -e, angular velocity e x (v_perp / d); the new piece starts at P along the old e
            pc = piece_of(m.p, m.n, r_t, v_t, m.piece)
            e = -pc.e
            omega = np.cross(pc.e, pc.v_perp / pc.d)
            c = r_t + 0.5 * ls * e
            new_X, new_V = body_state(c, e, v_t + np.cross(omega, c - r_t), omega)
            m.piece.e_keep = pc.e.copy()
        else:
            e = -r_t / max(float(np.linalg.norm(r_t)), 1e-300)
            new_X, new_V = body_state(r_t + 0.5 * ls * e, e, v_t, np.zeros(3))
            self.ledger.add_segment(m.p, m.n, new_X, new_V)
        old_ae = self._ae_indices()
        m.add_segment(new_X, new_V)
        mbs.Assemble()
        new_ae = self._ae_indices()
        q = np.concatenate([state[0], new_X - REF])
        v = np.concatenate([state[1], new_V])
        sd.SetODE2Coordinates(q.tolist(), configuration=exu.ConfigurationType.Initial)
        sd.SetODE2Coordinates_t(v.tolist(), configuration=exu.ConfigurationType.Initial)
        sd.SetODE2Coordinates_tt(np.zeros_like(q).tolist(), configuration=exu.ConfigurationType.Initial)
        ae = np.zeros(len(sd.GetAECoordinates(configuration=exu.ConfigurationType.Initial)))
        old = np.asarray(state[3])  # GetSystemState: (ODE2, ODE2_t, ODE1, AE, data)
        for key, idx in old_ae.items():  # the multipliers of the old items, where they now are
            ae[new_ae[key]] = old[idx]
        sd.SetAECoordinates(ae.tolist(), configuration=exu.ConfigurationType.Initial)
        rec.on_deploy(t_e, v[1] if m.has_rocket else math.nan)
        self.stats["deployments"] += 1
        return t_e

    def _ae_indices(self):
        """Global AE indices of every node (its Euler-parameter constraint) and joint, by item."""
        sd, m = self.model.mbs.systemData, self.model
        out = {("node", k): list(sd.GetNodeLTGAE(k)) for k in m.nodes}
        out.update({("joint", k): list(sd.GetObjectLTGAE(k)) for k in m.joints})
        return out

    # -- main loop -----------------------------------------------------------------------------
    def run(self):
        sc = self.sc
        t_max = sc.integration.t_max
        stops = sorted({b for b in sc.thrust.breakpoints_s if 0.0 < b < t_max - _EPS_T} | {t_max}) \
            if sc.kind == "miclic" else [t_max]
        t = 0.0
        status = "t_max"
        while t < t_max - _EPS_T:
            target = next(s for s in stops if s > t + _EPS_T)
            try:
                t_reached = self._advance(t, target)
            except SolverFailed as exc:
                log.warning("%s", exc)
                status, t = "diverged", (self.prev[0] if self.prev else t)
                break
            if self.event is None:
                t = t_reached
                continue
            kind, t_ev = self.event[:2]
            if kind in ("deploy", "rope"):  # located inside the step, then the rest of the step
                t_end = t_ev
                failed = False
                while kind in ("deploy", "rope"):
                    try:
                        t_e = self._deploy(t_end) if kind == "deploy" else self._rope_event(t_end, *self.event[2])
                        if t_e is None:  # at the step's end: the step again, accepted without the event
                            self.quiet_at = t_end
                            self._advance(self.prev[0], t_end)
                        else:
                            self._advance(t_e, t_end)
                    except SolverFailed as exc:
                        log.warning("%s", exc)
                        failed = True
                        break
                    if self.event is None:
                        break
                    kind, t_ev = self.event[:2]
                if failed:
                    status, t = "diverged", (self.prev[0] if self.prev else t)
                    break
                if self.event is None:
                    t = t_end
                    continue
            if kind in ("break", "regrid"):  # go on from the same state (without the rope / back on the grid)
                self._current_to_initial()
                t = t_ev
                continue
            if kind in ("impact", "rest", "landed"):
                status, t = "ok", t_ev
                break
            if kind == "diverged":
                status, t = "diverged", t_ev
                break
        return self._summary(status, t), self.rec.history_frame()

    def _summary(self, status: str, t: float) -> dict:
        if self.sc.kind != "miclic" or self.final is None:
            return self.rec.summary(status, t)
        t_f, X, V = self.final
        ledger = None
        if status != "diverged":
            assert abs(self.ledger.t - t_f) <= _EPS_T, "the ledger must end at the final accepted state"
            (w0, e0), (w1, e1) = self.ledger_states if self.ledger_states[0] is not None else [self.ledger_states[1]] * 2
            if self.sc.integration.end == "impact" and self.rec.impact is not None:
                # at the impact time, like range_m: linear in the step, so it still closes
                w = self.rec.impact.w
                w1, e1 = w0 + w * (w1 - w0), e0 + w * (e1 - e0)
            ledger = self.ledger.summary(e1, w1)
            res = ledger["energy_residual_rel"]
            if res > self.bounds.residual:  # no solution of the model (miclic.bounds)
                self.diverged_reason = ("energy_residual_rel", res, self.bounds.residual)
                log.warning("run diverged: energy_residual_rel = %.3g beyond the bound %.3g", res, self.bounds.residual)
                end = self.rec.impact.t if self.sc.integration.end == "impact" and self.rec.impact is not None else t
                return self.rec.summary("diverged", end)
        rest = status == "ok" and self.sc.integration.end == "rest"
        return self.rec.summary(status, t, X, ledger, rest)


def simulate_scenario(scenario: miclic.Scenario, settings: ExudynSettings | None = None, history: bool = True,
                      rocket_start=None):
    """Run one scenario; returns (summary dict, history DataFrame, wall time s, steps, driver).
    rocket_start: see ExudynModel."""
    settings = settings or ExudynSettings()
    drv = Driver(scenario, settings, history, rocket_start)
    t0 = time.perf_counter()
    drv.build()
    drv.build_time_s = time.perf_counter() - t0
    summary, hist = drv.run()
    wall = time.perf_counter() - t0
    return summary, hist, wall, drv.n_steps, drv

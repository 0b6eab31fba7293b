"""The Exudyn multibody system of a MICLIC scenario: rigid bodies, revolute joints, user loads.

- Every segment is an ObjectRigidBody2D on a NodeRigidBody2D (redundant x, y, angle of the
  centroid; reference coordinates zero, so node coordinates are absolute), with markers at its
  input (-l/2, 0) and output (+l/2, 0) points, joined by ObjectJointRevolute2D.
- The rocket is an ObjectRigidBody2D with the burnout mass and the smaller of J0, J_b, plus an
  ObjectGenericODE2 on the same node whose massMatrixUserFunction adds
  diag(m(t) - m_b, m(t) - m_b, J(t) - J_min): the mass matrix is exactly diag(m(t), m(t), J(t))
  at every Newton iteration (no parameter changes between steps).
- All external loads (gravity, thrust, aero, ground at the segment points and the rocket's base
  and nose, pull-out, arresting rope) come from ONE ObjectGenericODE2 over all nodes with a
  vectorised forceUserFunction, so they are evaluated inside every Newton iteration, and a
  jacobianUserFunction with their block-diagonal finite-difference Jacobian.
- The rope's history (`rope`, a RopeState) is read by the loads and changed only by the driver
  between accepted steps.
"""

from __future__ import annotations

import math

import exudyn as exu
import numpy as np
from exudyn.itemInterface import (MarkerBodyPosition, NodeRigidBody2D, ObjectGenericODE2, ObjectGround,
                                  ObjectJointRevolute2D, ObjectRigidBody2D)

import miclic

from .ledger import powers
from .loads import LoadParams, RopeState, block_jacobian, node_loads


class ExudynModel:
    """Builds and grows the multibody system; `n` is the number of deployed segments."""

    def __init__(self, scenario: miclic.Scenario, rocket_start=None):
        """rocket_start: (x m, y m, theta rad, vx m/s, vy m/s, q rad/s) of the rocket's centre of mass
        instead of the launch state of MODEL.md section 4 (for checks such as a rocket lying on the ground)."""
        self.scenario = scenario
        self.rocket_start = rocket_start
        self.p = LoadParams.from_scenario(scenario)
        self.SC = exu.SystemContainer()
        self.mbs = self.SC.AddSystem()
        mbs = self.mbs
        ground = mbs.AddObject(ObjectGround())
        self.ground_marker = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
        self.nodes: list[int] = []  # all nodes of the load object (rocket first for kind miclic)
        self.seg_nodes: list[int] = []
        self.joints: list[int] = []
        self.chunk_start = 0.0
        self.has_rocket = scenario.kind == "miclic"
        if self.has_rocket:
            self._add_rocket()
            self.tail_marker = self.base_marker
        else:
            self.tail_marker = self.ground_marker
        self.load_object = None
        self.rope = RopeState()

    @property
    def n(self) -> int:
        return len(self.seg_nodes)

    # -- building ------------------------------------------------------------------------------
    def _add_rocket(self):
        p, sc, mbs = self.p, self.scenario, self.mbs
        th = math.radians(sc.launch.elevation_deg)
        u = np.array([math.cos(th), math.sin(th)])
        r0 = p.x_cg * u  # base at P
        v0 = sc.launch.speed * u
        q0 = 0.0
        if self.rocket_start is not None:
            r0, th, v0, q0 = self.rocket_start[:2], self.rocket_start[2], self.rocket_start[3:5], self.rocket_start[5]
        self.rocket_node = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0.0, 0.0, 0.0],
                                                       initialCoordinates=[r0[0], r0[1], th],
                                                       initialVelocities=[v0[0], v0[1], q0]))
        self.m_base = p.m0 - p.m_prop
        self.J_base = min(p.J0, p.Jb)
        self.rocket_body = mbs.AddObject(ObjectRigidBody2D(mass=self.m_base, inertia=self.J_base,
                                                           nodeNumber=self.rocket_node))
        self.base_marker = mbs.AddMarker(MarkerBodyPosition(bodyNumber=self.rocket_body, localPosition=[-p.x_cg, 0.0, 0.0]))
        self.nodes.append(self.rocket_node)

        def mass_uf(mbs, t, item, q, q_t):
            dm = p.rocket_mass(t) - self.m_base
            dJ = p.rocket_inertia(t) - self.J_base
            return [[dm, 0.0, 0.0], [0.0, dm, 0.0], [0.0, 0.0, dJ]]

        mbs.AddObject(ObjectGenericODE2(nodeNumbers=[self.rocket_node], massMatrix=np.zeros((3, 3)),
                                        massMatrixUserFunction=mass_uf))

    def add_segment(self, X, V):
        """Add segment n+1 with centroid coordinates X = (x, y, phi) and rates V, jointed to the tail."""
        p, mbs = self.p, self.mbs
        k = self.n
        m = float(p.seg_mass[k])
        node = mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[0.0, 0.0, 0.0], initialCoordinates=list(map(float, X)),
                                           initialVelocities=list(map(float, V))))
        body = mbs.AddObject(ObjectRigidBody2D(mass=m, inertia=m * p.ls**2 / 12.0, nodeNumber=node))
        m_in = mbs.AddMarker(MarkerBodyPosition(bodyNumber=body, localPosition=[-0.5 * p.ls, 0.0, 0.0]))
        m_out = mbs.AddMarker(MarkerBodyPosition(bodyNumber=body, localPosition=[0.5 * p.ls, 0.0, 0.0]))
        self.joints.append(mbs.AddObject(ObjectJointRevolute2D(markerNumbers=[self.tail_marker, m_in])))
        self.tail_marker = m_out
        self.seg_nodes.append(node)
        self.nodes.append(node)
        if self.load_object is not None:
            mbs.SetObjectParameter(self.load_object, "nodeNumbers", list(self.nodes))

    def finish_loads(self):
        """Create the load object over the current nodes (call once, after the initial bodies)."""
        p = self.p
        constant_loads = not self.has_rocket and p.rho == 0.0 and not p.ground

        def fun(t):
            F = self.thrust(t) if self.has_rocket else 0.0
            return lambda X, V: node_loads(p, t, X, V, self.n, F, self.rope)

        def force_uf(mbs, t, item, q, q_t):
            X = np.asarray(q).reshape(-1, 3)
            V = np.asarray(q_t).reshape(-1, 3)
            return fun(t)(X, V).ravel()

        def jac_uf(mbs, t, item, q, q_t, f_q, f_v):
            X = np.asarray(q).reshape(-1, 3)
            V = np.asarray(q_t).reshape(-1, 3)
            if constant_loads:  # gravity only (validation chain): the load Jacobian is zero
                dX = dV = np.zeros((X.shape[0], 3, 3))
            else:
                dX, dV = block_jacobian(fun(t), X, V)
            blocks = -(f_q * dX + f_v * dV)  # LHS convention: minus the load derivative
            k = X.shape[0]
            base = 3 * np.arange(k)[:, None, None]
            rows = np.broadcast_to(base + np.arange(3)[None, :, None], blocks.shape)
            cols = np.broadcast_to(base + np.arange(3)[None, None, :], blocks.shape)
            keep = blocks != 0.0
            trip = np.stack([rows[keep], cols[keep], blocks[keep]], axis=1).astype(float)
            mc = exu.MatrixContainer()
            nq = 3 * k
            if trip.size == 0:
                trip = np.array([[0.0, 0.0, 1e-300]])
            mc.SetWithSparseMatrix(trip, numberOfRows=nq, numberOfColumns=nq, useDenseMatrix=False)
            return mc

        self.load_object = self.mbs.AddObject(ObjectGenericODE2(nodeNumbers=list(self.nodes), massMatrix=exu.MatrixContainer(), forceUserFunction=force_uf,
                                                                jacobianUserFunction=jac_uf))

    def thrust(self, t: float) -> float:
        """F(t), N: the right limit at the start of a chunk (its initial accelerations), the left limit
        elsewhere (the equations of a step hold at its end, inside the chunk's thrust piece)."""
        p = self.p
        if t <= self.chunk_start + 1e-12:
            return p.thrust_right(t)
        return p.thrust_at(t - 1e-10)

    def powers(self, t: float, X, V):
        """Power of each ledger term, W, at the state (X, V) with the loads the solver uses at t."""
        return powers(self.p, t, X, V, self.n, self.thrust(t), self.rope)

    # -- state access --------------------------------------------------------------------------
    def coords(self, config=exu.ConfigurationType.Current):
        """(X, V, A): node coordinates, rates, accelerations, arrays (k, 3), rocket first."""
        sd = self.mbs.systemData
        q = np.asarray(sd.GetODE2Coordinates(configuration=config)).reshape(-1, 3)
        v = np.asarray(sd.GetODE2Coordinates_t(configuration=config)).reshape(-1, 3)
        a = np.asarray(sd.GetODE2Coordinates_tt(configuration=config)).reshape(-1, 3)
        return q, v, a

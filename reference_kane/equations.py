"""Kane's equations of a pinned planar chain of uniform rods, in joint angles (docs/MODEL.md section 10).

Generalized coordinates are the joint angles q_k = phi_k - phi_{k-1} (phi_0 = 0 is the ground),
so the absolute rod angles are phi = L q with L the lower-triangular matrix of ones. Rod i has
mass m_i (kg), length l (m), centroidal inertia J_i = m_i l^2 / 12 (kg m^2); its centroid is
r_i = sum_{j<i} l e_j + (l/2) e_i with e_j = (cos phi_j, sin phi_j), n_j = (-sin phi_j, cos phi_j).

The partial velocity of centroid i with respect to phi_j is c_ij n_j, with c_ij = l (j < i),
l/2 (j = i), 0 (j > i). Kane's equations in the absolute angles then read

    sum_k [S_jk cos(phi_j - phi_k) + J_j delta_jk] phidd_k = Q_j + sum_k S_jk sin(phi_k - phi_j) phid_k^2

with the constant S_jk = sum_i m_i c_ij c_ik (kg m^2) and the gravity torques
Q_j = -g cos(phi_j) sum_i m_i c_ij (N m). Projected on the joint angles (partial velocities
times L) this is the dense system (L^T M L) qdd = L^T rhs, solved with numpy every RK4 stage:
the paper's "traditional" method, O(N^3) per evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ChainModel:
    """Constant data of the chain: rod masses (kg), rod length (m), gravity (m/s^2)."""

    masses: np.ndarray
    length: float
    gravity: float

    @property
    def n(self) -> int:
        return len(self.masses)

    @property
    def lever(self) -> np.ndarray:
        """c_ij (m): lever of rod j's rotation on centroid i."""
        n, l = self.n, self.length
        c = np.tril(np.full((n, n), l), -1)
        c[np.diag_indices(n)] = l / 2.0
        return c

    @property
    def S(self) -> np.ndarray:
        """S_jk = sum_i m_i c_ij c_ik, kg m^2."""
        c = self.lever
        return c.T @ (self.masses[:, None] * c)

    @property
    def inertias(self) -> np.ndarray:
        """Centroidal inertias m l^2 / 12, kg m^2."""
        return self.masses * self.length**2 / 12.0

    @property
    def gravity_lever(self) -> np.ndarray:
        """sum_i m_i c_ij, kg m."""
        return self.masses @ self.lever


class KaneChain:
    """Dense equations of motion of the pinned chain; `accelerations` is the RK4 right-hand side."""

    def __init__(self, model: ChainModel):
        self.model = model
        self.S = model.S
        self.J = model.inertias
        self.G = model.gravity_lever
        n = model.n
        self.L = np.tril(np.ones((n, n)))  # phi = L q

    def mass_matrix_phi(self, phi: np.ndarray) -> np.ndarray:
        """M(phi) in absolute angles, kg m^2 (dense N x N)."""
        c, s = np.cos(phi), np.sin(phi)
        cos_diff = np.outer(c, c) + np.outer(s, s)  # cos(phi_j - phi_k)
        return self.S * cos_diff + np.diag(self.J)

    def rhs_phi(self, phi: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Generalized forces minus velocity terms in absolute angles, N m."""
        c, s = np.cos(phi), np.sin(phi)
        sin_kj = np.outer(c, s) - np.outer(s, c)  # [j, k] = sin(phi_k - phi_j)
        return -self.model.gravity * c * self.G + (self.S * sin_kj) @ (omega**2)

    def accelerations(self, phi: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Absolute angular accelerations phidd (rad/s^2), from the joint-angle system.

        Solves (L^T M L) qdd = L^T rhs with numpy (O(N^3)) and returns phidd = L qdd.
        """
        M = self.mass_matrix_phi(phi)
        f = self.rhs_phi(phi, omega)
        L = self.L
        qdd = np.linalg.solve(L.T @ M @ L, L.T @ f)
        return L @ qdd

    # -- diagnostics ---------------------------------------------------------------------------
    def centroid_kinematics(self, phi, omega, phidd):
        """Centroid positions (m), velocities (m/s) and accelerations (m/s^2), arrays (N, 2)."""
        c = self.model.lever
        e = np.stack([np.cos(phi), np.sin(phi)], axis=1)
        nv = np.stack([-np.sin(phi), np.cos(phi)], axis=1)
        r = c @ e
        v = c @ (nv * omega[:, None])
        a = c @ (nv * phidd[:, None] - e * (omega**2)[:, None])
        return r, v, a

    def pin_force(self, phi, omega):
        """Force of the ground pin on rod 1 at the origin, N (2,): sum m_i (a_i - g)."""
        phidd = self.accelerations(phi, omega)
        _, _, a = self.centroid_kinematics(phi, omega, phidd)
        g = np.array([0.0, -self.model.gravity])
        return (self.model.masses[:, None] * (a - g)).sum(axis=0)

    def energy(self, phi, omega) -> float:
        """Kinetic plus potential energy, J (zero potential at y = 0)."""
        M = self.mass_matrix_phi(phi)
        r, _, _ = self.centroid_kinematics(phi, omega, np.zeros_like(phi))
        return 0.5 * omega @ M @ omega + self.model.gravity * float(self.model.masses @ r[:, 1])

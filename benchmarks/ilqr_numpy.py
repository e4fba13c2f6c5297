"""Reference: the planner's recursive (Riccati) iLQR written in NumPy, with NumPy DH
kinematics, for `fruitpack bench ilqr_dispose`. Same cost (the smoothness term on the
change of controls through the state augmented with the previous control), same warm start
(DLS IK through the keypoints), same line search as src_cpp/src/ilqr_planner.cpp. Not used by
the product."""

import numpy as np
from scipy.spatial.transform import Rotation

from fruitpack.robot import dh


class NumpyKinematics:
    def __init__(self, robot, gripper):
        self.robot, self.gripper = robot, gripper

    def forward_jacobian(self, q):
        r = self.robot
        T = np.eye(4)
        origins, axes = [], []
        for (a, d, alpha), theta in zip(r.dh_modified, q):
            T = T @ dh.craig_transform(a, d, alpha, theta)
            origins.append(T[:3, 3].copy())
            axes.append(T[:3, 2].copy())
        a, d, alpha = r.flange
        T = T @ dh.craig_transform(a, d, alpha, 0.0)
        c, s = np.cos(r.hand_yaw_on_flange), np.sin(r.hand_yaw_on_flange)
        H = np.eye(4)
        H[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
        H[2, 3] = 0.0
        tcp = np.eye(4)
        tcp[2, 3] = self.gripper.tcp_z
        T = T @ H @ tcp
        J = np.zeros((6, 7))
        for i in range(7):
            J[:3, i] = np.cross(axes[i], T[:3, 3] - origins[i])
            J[3:, i] = axes[i]
        return T, J


def rot_err(R, R_target):
    return Rotation.from_matrix(R @ R_target.T).as_rotvec()


class NumpyIlqr:
    def __init__(
        self,
        kin,
        lower,
        upper,
        vmax,
        dt=0.05,
        control_weight=1e-2,
        limit_weight=1e4,
        joint_margin=0.05,
        velocity_fraction=0.8,
        max_iterations=100,
        tolerance=1e-7,
        stop_pos=1e-4,
        stop_rot=1e-3,
        stop_tolerance=1e-3,
        smoothness=0.0,
    ):
        self.kin = kin
        self.lo, self.hi = lower + joint_margin, upper - joint_margin
        self.vmax = vmax * velocity_fraction
        self.dt, self.R, self.W = dt, control_weight, limit_weight
        self.max_iterations, self.tol = max_iterations, tolerance
        self.stop_pos, self.stop_rot, self.stop_tol = stop_pos, stop_rot, stop_tolerance
        self.w = smoothness

    def ik(self, target, seed, iterations=200, damping=1e-2):
        q = np.clip(seed, self.lo, self.hi)
        for _ in range(iterations):
            T, J = self.kin.forward_jacobian(q)
            e = np.concatenate([target[:3, 3] - T[:3, 3], -rot_err(T[:3, :3], target[:3, :3])])
            if np.linalg.norm(e[:3]) < 1e-5 and np.linalg.norm(e[3:]) < 1e-4:
                break
            dq = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(6), e)
            n = np.linalg.norm(dq)
            if n > 0.3:
                dq *= 0.3 / n
            q = np.clip(q + dq, self.lo, self.hi)
        return q

    def cost(self, x, u, keypoints):
        c = 0.5 * self.R * np.sum(u**2)
        if self.w > 0:  # from rest and back to rest
            c += 0.5 * self.w * (np.sum(u[0] ** 2) + np.sum(u[-1] ** 2) + np.sum(np.diff(u, axis=0) ** 2))
        c += 0.5 * self.W * np.sum(np.maximum(np.abs(u) - self.vmax, 0) ** 2)
        c += 0.5 * self.W * np.sum(np.maximum(x[1:] - self.hi, 0) ** 2 + np.maximum(self.lo - x[1:], 0) ** 2)
        for step, target, wp, wr in keypoints:
            T, _ = self.kin.forward_jacobian(x[step])
            c += 0.5 * (
                wp**2 * np.sum((T[:3, 3] - target[:3, 3]) ** 2)
                + wr**2 * np.sum(rot_err(T[:3, :3], target[:3, :3]) ** 2)
            )
        return c

    def reached(self, x, keypoints):
        last = max(k[0] for k in keypoints)
        for step, target, _, _ in keypoints:
            scale = 1.0 if step == last else 10.0
            T, _ = self.kin.forward_jacobian(x[step])
            if (
                np.linalg.norm(T[:3, 3] - target[:3, 3]) > scale * self.stop_pos
                or np.linalg.norm(rot_err(T[:3, :3], target[:3, :3])) > scale * self.stop_rot
            ):
                return False
        return True

    def plan(self, q0, horizon, keypoints):
        dt, n = self.dt, 7
        u = np.zeros((horizon, n))
        q_prev, s_prev = q0, 0
        for step, target, _, _ in sorted(keypoints, key=lambda k: k[0]):
            q_kp = self.ik(target, q_prev)
            u[s_prev:step] = (q_kp - q_prev) / ((step - s_prev) * dt)
            q_prev, s_prev = q_kp, step
        x = np.concatenate([[q0], q0 + dt * np.cumsum(u, axis=0)])
        at = {}
        for kp in keypoints:
            at.setdefault(kp[0], []).append(kp)
        cost, reg = self.cost(x, u, keypoints), 1e-6
        w, eye = self.w, np.eye(n)
        Kq, Kp = np.zeros((horizon, n, n)), np.zeros((horizon, n, n))
        k = np.zeros((horizon, n))
        for it in range(self.max_iterations):  # noqa: B007 (the count is returned)

            def state_cost(t, x=x):
                lx, lxx = np.zeros(n), np.zeros((n, n))
                over, under = x[t] > self.hi, x[t] < self.lo
                lx += self.W * (np.where(over, x[t] - self.hi, 0) + np.where(under, x[t] - self.lo, 0))
                lxx[np.diag_indices(n)] += self.W * (over | under)
                for _, target, wp, wr in at.get(t, []):
                    T, J = self.kin.forward_jacobian(x[t])
                    r = np.concatenate([wp * (T[:3, 3] - target[:3, 3]), wr * rot_err(T[:3, :3], target[:3, :3])])
                    Jr = np.vstack([wp * J[:3], wr * J[3:]])
                    lx += Jr.T @ r
                    lxx += Jr.T @ Jr
                return lx, lxx

            # value blocks of the augmented state (q, p = previous control)
            Vq, Vqq = state_cost(horizon)
            Vp, Vqp, Vpp = w * u[-1], np.zeros((n, n)), w * eye
            for t in range(horizon - 1, -1, -1):
                p = u[t - 1] if t > 0 else np.zeros(n)
                over = np.abs(u[t]) - self.vmax
                lu = self.R * u[t] + w * (u[t] - p) + self.W * np.where(over > 0, over * np.sign(u[t]), 0)
                luu = (self.R + w) * eye + np.diag(self.W * (over > 0))
                Qu = lu + dt * Vq + Vp
                Quu = luu + dt * dt * Vqq + dt * (Vqp + Vqp.T) + Vpp + reg * eye
                Quq = dt * Vqq + Vqp.T
                np.linalg.cholesky(Quu)  # as the C++: a non-positive-definite Q_uu is an error
                k[t] = -np.linalg.solve(Quu, Qu)
                Kq[t] = -np.linalg.solve(Quu, Quq)
                Kp[t] = w * np.linalg.inv(Quu)
                Vq_new = Vq + Quq.T @ k[t]
                Vp_new = w * (p - u[t]) - w * k[t]
                Vqq_new = Vqq + Quq.T @ Kq[t]
                Vqp, Vpp_new = Quq.T @ Kp[t], w * eye - w * Kp[t]
                if t > 0:
                    lx, lxx = state_cost(t)
                    Vq_new, Vqq_new = Vq_new + lx, Vqq_new + lxx
                Vq, Vp, Vqq, Vpp = Vq_new, Vp_new, 0.5 * (Vqq_new + Vqq_new.T), 0.5 * (Vpp_new + Vpp_new.T)
            accepted = False
            for alpha in (1.0, 0.5, 0.25, 0.1, 0.05, 0.01, 0.002):
                xn = np.empty_like(x)
                un = np.empty_like(u)
                xn[0] = q0
                for t in range(horizon):
                    dp = un[t - 1] - u[t - 1] if t > 0 else np.zeros(n)
                    un[t] = u[t] + alpha * k[t] + Kq[t] @ (xn[t] - x[t]) + Kp[t] @ dp
                    xn[t + 1] = xn[t] + dt * un[t]
                new_cost = self.cost(xn, un, keypoints)
                if np.isfinite(new_cost) and new_cost < cost:
                    accepted = True
                    break
            if not accepted:
                reg *= 10
                if reg > 1e8:
                    break
                continue
            decrease = (cost - new_cost) / max(cost, 1e-12)
            x, u, cost, reg = xn, un, new_cost, max(reg / 10, 1e-9)
            if decrease < self.tol or (decrease < self.stop_tol and self.reached(x, keypoints)):
                break
        return x, u, Kq, it + 1

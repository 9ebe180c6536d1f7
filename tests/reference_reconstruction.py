"""An independent numpy/scipy implementation of the flight-path reconstruction
(error-state EKF + RTS smoother, without scale factors and without the
innovation gate), written from the equations of docs/reconstruction.md with
scipy's Rotation for the attitude algebra. The tests compare the C++ core against it; bench/ uses it as the
baseline."""
import numpy as np
from scipy.spatial.transform import Rotation

# Error-state layout without scale factors (as the core's StateLayout(false)).
POS, VEL, ATT, BG, BA, WIND, VA, OFF, N = 0, 3, 6, 9, 12, 15, 17, 18, 19


def euler(rot):
    psi, theta, phi = rot.as_euler("ZYX")
    return np.array([phi, theta, psi])


def euler_jacobian(e):
    sp, cp, tt, ct = np.sin(e[0]), np.cos(e[0]), np.tan(e[1]), np.cos(e[1])
    return np.array([[1, sp * tt, cp * tt], [0, cp, -sp], [0, sp / ct, cp / ct]])


def skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def boxplus(x, rot, dx):
    y = x + dx
    y[ATT:ATT + 3] = 0.0
    return y, rot * Rotation.from_rotvec(dx[ATT:ATT + 3])


def boxminus(xa, ra, xb, rb):
    d = xa - xb
    d[ATT:ATT + 3] = (rb.inv() * ra).as_rotvec()
    return d


def first(m):
    return m[np.flatnonzero(np.isfinite(m).all(axis=1))[0]]


def reconstruct(dt, gyro, accel, attitude, position, velocity, o):
    """Smoothed states (n x 19, attitude as Euler angles) and innovations (n x 11)."""
    n = len(gyro)
    x = np.zeros(N)
    x[POS:POS + 3], x[VEL:VEL + 3] = first(position), first(velocity)
    x[VA] = np.hypot(*x[VEL:VEL + 2])
    e0 = first(attitude)
    rot = Rotation.from_euler("ZYX", e0[::-1])
    sig = np.r_[o.position_noise, o.velocity_noise, o.attitude_noise, [o.gyro_bias_prior] * 3,
                [o.accel_bias_prior] * 3, [o.wind_prior] * 2, o.airspeed_prior, o.heading_offset_prior]
    P = np.diag(sig ** 2)
    walk = np.zeros(N)
    walk[BG:BG + 3], walk[BA:BA + 3] = o.gyro_bias_walk, o.accel_bias_walk
    walk[WIND:WIND + 2], walk[VA], walk[OFF] = o.wind_walk, o.airspeed_walk, o.heading_offset_walk
    g = np.asarray(o.gravity)
    held = [first(gyro), first(accel)]
    sigma_air = o.air_velocity_noise * np.sqrt(o.air_velocity_correlation_time / dt)
    meas_std = np.r_[o.position_noise, o.velocity_noise, o.attitude_noise, sigma_air, sigma_air]
    store = []
    innovation = np.full((n, 11), np.nan)
    F = np.eye(N)
    for k in range(n):
        if k > 0:
            for i, m in enumerate((gyro, accel)):
                a, b = np.isfinite(m[k - 1]).all(), np.isfinite(m[k]).all()
                if a or b:
                    held[i] = 0.5 * (m[k - 1] + m[k]) if a and b else (m[k - 1] if a else m[k])
            w, f = held[0] - x[BG:BG + 3], held[1] - x[BA:BA + 3]
            R = rot.as_matrix()
            acc = R @ f + g
            x[POS:POS + 3] += x[VEL:VEL + 3] * dt + 0.5 * acc * dt * dt
            x[VEL:VEL + 3] += acc * dt
            dR = Rotation.from_rotvec(w * dt)
            F = np.eye(N)
            F[POS:POS + 3, VEL:VEL + 3] = np.eye(3) * dt
            F[VEL:VEL + 3, ATT:ATT + 3] = -R @ skew(f) * dt
            F[VEL:VEL + 3, BA:BA + 3] = -R * dt
            F[ATT:ATT + 3, ATT:ATT + 3] = dR.as_matrix().T
            F[ATT:ATT + 3, BG:BG + 3] = -np.eye(3) * dt
            Q = np.diag(walk ** 2 * dt)
            Q[VEL:VEL + 3, VEL:VEL + 3] = R @ np.diag((np.asarray(o.accel_noise) * dt) ** 2) @ R.T
            Q[ATT:ATT + 3, ATT:ATT + 3] = np.diag((np.asarray(o.gyro_noise) * dt) ** 2)
            rot = rot * dR
            P = F @ P @ F.T + Q
        predicted = (x.copy(), rot, P.copy(), F)

        e = euler(rot)
        J = euler_jacobian(e)
        chi = e[2] + x[OFF]
        along, across = np.array([np.cos(chi), np.sin(chi)]), np.array([-np.sin(chi), np.cos(chi)])
        H = np.zeros((11, N))
        y = np.empty(11)
        H[0:3, POS:POS + 3] = H[3:6, VEL:VEL + 3] = np.eye(3)
        y[0:3], y[3:6] = position[k] - x[POS:POS + 3], velocity[k] - x[VEL:VEL + 3]
        H[6:9, ATT:ATT + 3] = J
        y[6:9] = np.remainder(attitude[k] - e + np.pi, 2 * np.pi) - np.pi
        y[9:11] = -(x[VEL:VEL + 2] - x[VA] * along - x[WIND:WIND + 2])
        H[9:11, VEL:VEL + 2] = np.eye(2)
        H[9:11, ATT:ATT + 3] = -x[VA] * np.outer(across, J[2])
        H[9:11, VA], H[9:11, OFF] = -along, -x[VA] * across
        H[9:11, WIND:WIND + 2] = -np.eye(2)
        ok = np.isfinite(y)
        H, y, r2 = H[ok], y[ok], meas_std[ok] ** 2
        S = H @ P @ H.T + np.diag(r2)
        K = np.linalg.solve(S, H @ P).T
        x, rot = boxplus(x, rot, K @ y)
        P = P - K @ S @ K.T
        P = 0.5 * (P + P.T)
        innovation[k, ok] = y
        store.append((predicted, (x.copy(), rot, P.copy())))

    states = np.empty((n, N))
    xs, rs, Ps = store[-1][1]
    states[-1] = xs
    states[-1, ATT:ATT + 3] = euler(rs)
    for k in range(n - 2, -1, -1):
        (xp, rp, Pp, Fk), _ = store[k + 1]
        xf, rf, Pf = store[k][1]
        C = np.linalg.solve(Pp, Fk @ Pf).T
        xs, rs = boxplus(xf, rf, C @ boxminus(xs, rs, xp, rp))
        Ps = Pf + C @ (Ps - Pp) @ C.T
        states[k] = xs
        states[k, ATT:ATT + 3] = euler(rs)
    return states, innovation

"""Random kinematic trees of every joint type, for cross-checks against peers."""
import numpy as np

import alexcore as ac
from alexcore.model import rpy_matrix

JOINTS = ["revolute", "prismatic", "universal", "spherical", "fixed"]


def random_inertia(rng):
    A = rng.standard_normal((3, 3))
    Q, _ = np.linalg.qr(A)
    d = rng.uniform(0.5, 2.0, 3)
    d = np.sort(d)
    d[2] = min(d[2], d[0] + d[1] - 0.05)   # keep the triangle inequality
    return Q @ np.diag(d) @ Q.T


def random_tree(rng, n=8, root="free", joints=JOINTS):
    b = ac.ModelBuilder()
    names = []
    for i in range(n):
        kind = root if i == 0 else joints[i % len(joints)] if i < len(joints) + 1 else rng.choice(joints)
        parent = "world" if i == 0 else names[rng.integers(0, i)]
        R = rpy_matrix(rng.uniform(-1, 1, 3))
        t = rng.uniform(-0.5, 0.5, 3)
        if kind == "free":   # a free joint's placement is the identity
            R, t = np.eye(3), np.zeros(3)
        axis = rng.standard_normal(3)
        axis /= np.linalg.norm(axis)
        axis2 = np.cross(axis, rng.standard_normal(3))
        axis2 /= np.linalg.norm(axis2)
        name = f"b{i}"
        b.add_body(name, parent, kind, R, t, rng.uniform(0.5, 3.0), rng.uniform(-0.3, 0.3, 3),
                   random_inertia(rng), axis, axis2)
        names.append(name)
    return b.build()


def random_state(model, rng):
    q = ac.integrate(model, ac.neutral(model), rng.standard_normal(model.nv))
    return q, rng.standard_normal(model.nv), rng.standard_normal(model.nv)

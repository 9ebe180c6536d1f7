"""Random kinematic trees of every joint type, for cross-checks against peers."""
import numpy as np

import alexcore as ac
from alexcore.mechanics.model import rpy_matrix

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


def pinocchio_chain(model):
    """The tree built with Pinocchio's API: a universal joint as two hinges in a chain through a
    massless middle body (from MJCF Pinocchio makes it one composite joint, whose derivatives
    leave out that the first axis stays put when the second turns: docs/multibody.md); a fixed
    joint's body merged into its parent, as Pinocchio does."""
    import pinocchio as pin   # here: the trees alone serve tests that run without Pinocchio (sanitizers)

    pm = pin.Model()
    pm.gravity.linear[:] = model.gravity
    frame_of = {-1: (0, pin.SE3.Identity())}   # our body -> (Pinocchio joint, our body frame in it)
    for i in range(model.nbodies):
        b = model.body(i)
        parent, X = frame_of[b["parent"]]
        placement = X * pin.SE3(b["placement_R"], b["placement_t"])
        inertia = pin.Inertia(b["mass"], b["com"], b["inertia"])
        if b["joint"] == "fixed":
            pm.appendBodyToJoint(parent, inertia, placement)
            frame_of[i] = (parent, placement)
            continue
        if b["joint"] == "universal":
            parent = pm.addJoint(parent, pin.JointModelRevoluteUnaligned(b["axis"]), placement, b["name"] + "_first")
            pm.appendBodyToJoint(parent, pin.Inertia.Zero(), pin.SE3.Identity())
            joint, placement = pin.JointModelRevoluteUnaligned(b["axis2"]), pin.SE3.Identity()
        else:
            joint = {"free": pin.JointModelFreeFlyer, "spherical": pin.JointModelSpherical}.get(b["joint"])
            joint = joint() if joint else {"revolute": pin.JointModelRevoluteUnaligned,
                                           "prismatic": pin.JointModelPrismaticUnaligned}[b["joint"]](b["axis"])
        frame_of[i] = (pm.addJoint(parent, joint, placement, b["name"]), pin.SE3.Identity())
        pm.appendBodyToJoint(frame_of[i][0], inertia, pin.SE3.Identity())
    assert (pm.nq, pm.nv) == (model.nq, model.nv)
    return pm

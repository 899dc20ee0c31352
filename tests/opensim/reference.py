"""OpenSim 4.6 as the reference for a compiled OpenSim model (tests/opensim.rs).

    python reference.py MODEL.osim SEED SAMPLES > reference.json

At SAMPLES random states (seeded), with every force off and every coordinate unlocked, prints the
coordinates in OpenSim's multibody-tree order and per state: q, u (= qdot) and udot by
coordinate name, the generalized forces of the InverseDynamicsSolver and the mass matrix (tree
order), the whole-body centre of mass and each body's rotation and origin in ground; and three
random external loads (a force at a point and a free moment on a body, in ground) with the
generalized forces that OpenSim's solver gives with them applied.
"""
import json
import sys

import numpy as np
import opensim as osim


def external_loads(model, state, solver, acc, tau, rng):
    """Three random wrenches on random bodies, and the generalized forces with them applied.

    The solver's form with applied forces uses those alone (not gravity): the loads' share is
    the difference of two such solves, added to the free motion's forces (inverse dynamics is
    linear in the applied forces)."""
    bodies = list(model.getBodySet())
    n = len(bodies) + 1
    zero = osim.SpatialVec(osim.Vec3(0, 0, 0), osim.Vec3(0, 0, 0))
    none = osim.VectorOfSpatialVec(n, zero)
    applied = osim.VectorOfSpatialVec(n, zero)
    mobility = osim.Vector(model.getNumCoordinates(), 0.0)
    loads = []
    for _ in range(3):
        body = bodies[int(rng.integers(len(bodies)))]
        f, p, m = (rng.uniform(-300, 300, 3), rng.uniform(-1, 1, 3), rng.uniform(-20, 20, 3))
        o = body.getTransformInGround(state).p()
        o = np.array([o.get(i) for i in range(3)])
        moment = np.cross(p - o, f) + m
        k = int(body.getMobilizedBodyIndex())
        old = applied.get(k)
        applied.set(k, osim.SpatialVec(
            osim.Vec3(*(moment + [old.get(0).get(i) for i in range(3)])),
            osim.Vec3(*(f + [old.get(1).get(i) for i in range(3)]))))
        loads.append({"body": body.getName(), "force": list(f), "point": list(p), "torque": list(m)})
    with_loads = solver.solve(state, acc, mobility, applied)
    without = solver.solve(state, acc, mobility, none)
    size = acc.size()
    return loads, [tau.get(i) + with_loads.get(i) - without.get(i) for i in range(size)]


def main(path, seed, samples):
    osim.Logger.setLevelString("error")
    osim.Logger.removeFileSink()  # no opensim.log in the working folder
    model = osim.Model(path)
    # Rigid-body dynamics alone: no muscle, actuator, contact or limit force applies.
    for force in model.getForceSet():
        force.set_appliesForce(False)
    state = model.initSystem()
    coords = model.getCoordinateSet()
    names = [coords.get(i).getName() for i in range(coords.getSize())]
    order = model.getCoordinateNamesInMultibodyTreeOrder()
    tree = [order.getElt(i) for i in range(order.size())]
    rng = np.random.default_rng(seed)
    solver = osim.InverseDynamicsSolver(model)
    out = {"coordinates": tree, "samples": []}
    for _ in range(samples):
        q = {n: float(rng.uniform(-1.0, 1.0)) for n in names}
        u = {n: float(rng.uniform(-2.0, 2.0)) for n in names}
        udot = {n: float(rng.uniform(-5.0, 5.0)) for n in names}
        for n in names:
            c = coords.get(n)
            c.setLocked(state, False)
            c.setValue(state, q[n], False)
            c.setSpeedValue(state, u[n])
        model.realizeVelocity(state)
        acc = osim.Vector(len(tree), 0.0)
        for i, n in enumerate(tree):
            acc.set(i, udot[n])
        tau = solver.solve(state, acc)
        m = osim.Matrix()
        model.getMatterSubsystem().calcM(state, m)
        com = model.calcMassCenterPosition(state)
        loads, tau_loaded = external_loads(model, state, solver, acc, tau, rng)
        bodies = {}
        for b in model.getBodySet():
            t = b.getTransformInGround(state)
            bodies[b.getName()] = {
                "R": [[t.R().get(i, j) for j in range(3)] for i in range(3)],
                "p": [t.p().get(i) for i in range(3)],
            }
        out["samples"].append({
            "q": q,
            "u": u,
            "udot": udot,
            "tau": [tau.get(i) for i in range(len(tree))],
            "mass_matrix": [[m.get(i, j) for j in range(len(tree))] for i in range(len(tree))],
            "com": [com.get(i) for i in range(3)],
            "loads": loads,
            "tau_loaded": tau_loaded,
            "bodies": bodies,
        })
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))

"""A synthetic walking trial of Gait2392 whose ground reactions are what its motion needs,
computed by OpenSim 4.6: the shipped trial of `gaitgen analyse` (models/opensim/walk/).

    python models/opensim/make_walk.py [OUT_DIR]

The motion (walk_ik.mot, 100 Hz, degrees): two strides at 1.1 s a stride. The joint angles are
smooth periodic curves of the shape of normal gait (hip flexion 30 deg at heel strike, extension
10 deg at push-off; knee flexion peaks of 15 deg in loading and 60 deg in swing; ankle
dorsiflexion through stance, plantarflexion at push-off), the pelvis's rotations small
oscillations, the left side half a stride behind the right. The pelvis translates so that each
stance foot's ankle centre stays where it landed: the pelvis follows the stance ankle, blended
smoothly between the two ankles through double support (each foot's stance is 62% of the stride,
double support 12%).

The ground reactions (walk_grf.mot, 600 Hz, two plates): at each instant the wrench the ground
must exert for the motion, by OpenSim's InverseDynamicsSolver (the pelvis's six generalized
forces with no load, and the six a unit force or moment on the pelvis adds: the wrench that
zeroes them). It is shared between the feet by each foot's stance weight (one foot carries it all
in single support, the load moves over smoothly in double support), each plate's force acting at
the wrench's centre of pressure on the floor (y = 0) with the vertical free moment that remains.
Plates off their foot read zero. Then gaussian noise (2 N a force component, 1 mm the centre of
pressure, seeded) on a loaded plate, as a plate measures. external_loads.xml applies plate 1 to
calcn_r and plate 2 to calcn_l, in ground.

Measured on it, the ZMP from the kinematics and the COP differ only by the 6 Hz filter of the
coordinates and the noise: the trial checks the chain from the files to the measures.
"""
import os
import sys

import numpy as np
import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
MODEL = os.path.join(HERE, "gait2392_subject01.osim")
STRIDE = 1.1  # s
STANCE = 0.62  # of the stride
START_PHASE = 0.05  # in double support, right foot leading
DURATION = 2.26  # s: ends in double support
RATE = 1200  # Hz, the computation's grid
MOTION_EVERY = 12  # 100 Hz
GRF_EVERY = 2  # 600 Hz
ANKLE_HEIGHT = 0.075  # m, the ankle centre above the floor in stance


def bump(phase, centre, width):
    """A periodic gaussian bump of unit height."""
    return sum(np.exp(-(((phase - centre + k) / width) ** 2)) for k in (-1, 0, 1))


def angles(phase):
    """One side's joint angles (degrees) at stride phase 0 = its heel strike."""
    # Flexed at heel strike, extending through stance to toe-off, flexing through swing: a
    # cosine on a warped phase whose half falls at toe-off.
    warped = phase + 0.15 * np.sin(2 * np.pi * phase)
    hip = 10 + 21 * np.cos(2 * np.pi * warped)
    knee = 4 + 15 * bump(phase, 0.15, 0.08) + 56 * bump(phase, 0.72, 0.11)
    ankle = 2 - 5 * bump(phase, 0.06, 0.04) + 9 * bump(phase, 0.42, 0.12) - 22 * bump(phase, 0.64, 0.06)
    adduction = 3 * np.sin(2 * np.pi * (phase - 0.05))
    return {"hip_flexion": hip, "knee_angle": -knee, "ankle_angle": ankle, "hip_adduction": adduction,
            "hip_rotation": 0 * phase, "subtalar_angle": 0 * phase, "mtp_angle": 0 * phase}


def smoothstep(x):
    x = np.clip(x, 0, 1)
    return x * x * x * (10 - 15 * x + 6 * x * x)


def left_weight(phase):
    """The left foot's share of the load at right-stride phase `phase`: it takes the load over
    while the right foot's stance ends (0.5-0.62) and gives it back at its own (0-0.12)."""
    p = np.mod(phase, 1.0)
    rise = smoothstep((p - 0.5) / (STANCE - 0.5))
    fall = 1 - smoothstep(p / (STANCE - 0.5))
    return np.where(p >= 0.5, rise, fall)


def motion(time):
    """Every coordinate but the pelvis translations (degrees), by name."""
    phase = START_PHASE + time / STRIDE
    q = {}
    for side, shift in (("r", 0.0), ("l", 0.5)):
        for name, v in angles(np.mod(phase - shift, 1.0)).items():
            q[f"{name}_{side}"] = v
    q["pelvis_tilt"] = -2 + 2 * np.sin(4 * np.pi * phase)
    q["pelvis_list"] = 3 * np.sin(2 * np.pi * phase)
    q["pelvis_rotation"] = 4 * np.cos(2 * np.pi * phase)
    q["lumbar_extension"] = -4 + 0 * phase
    q["lumbar_bending"] = -1.5 * np.sin(2 * np.pi * phase)
    q["lumbar_rotation"] = -2 * np.cos(2 * np.pi * phase)
    return q


def smooth(t, x, period, progression, cap):
    """The least-squares fit of `x` by a constant (and a line when `progression`) and the first
    harmonic of `period`, the harmonic's amplitude at most `cap` (m)."""
    w = 2 * np.pi / period
    columns = [np.ones_like(t)] + ([t] if progression else []) + [np.cos(w * t), np.sin(w * t)]
    basis = np.column_stack(columns)
    c, *_ = np.linalg.lstsq(basis, x, rcond=None)
    amplitude = np.hypot(c[-2], c[-1])
    if amplitude > cap:
        c[-2:] *= cap / amplitude
    return basis @ c


def vec(v):
    return np.array([v.get(i) for i in range(3)])


def main(out):
    osim.Logger.setLevelString("error")
    osim.Logger.removeFileSink()
    os.makedirs(out, exist_ok=True)
    model = osim.Model(MODEL)
    for force in model.getForceSet():
        force.set_appliesForce(False)
    state = model.initSystem()
    coords = model.getCoordinateSet()
    names = [coords.get(i).getName() for i in range(coords.getSize())]
    bodies = model.getBodySet()
    talus = {s: bodies.get(f"talus_{s}") for s in "rl"}
    t = np.arange(int(round(DURATION * RATE)) + 1) / RATE
    q = motion(t)
    w_left = left_weight(START_PHASE + t / STRIDE)
    weight = {"r": 1 - w_left, "l": w_left}

    def place(k, pelvis):
        for n in names:
            c = coords.get(n)
            c.setLocked(state, False)
            if n in ("pelvis_tx", "pelvis_ty", "pelvis_tz"):
                c.setValue(state, pelvis["xyz".index(n[-1])], False)
            else:
                c.setValue(state, np.radians(q[n][k]), False)
        model.realizePosition(state)

    # The pelvis follows the stance ankles' anchors.
    zero = np.zeros(3)
    pelvis = np.zeros((len(t), 3))
    place(0, zero)
    anchor = {s: vec(talus[s].getPositionInGround(state)) for s in "rl"}
    for s in "rl":
        anchor[s][1] = ANKLE_HEIGHT
    for k in range(len(t)):
        place(k, zero)
        ankle = {s: vec(talus[s].getPositionInGround(state)) for s in "rl"}
        if k > 0:
            for s in "rl":
                # A foot about to take load lands where it is.
                if weight[s][k - 1] == 0 and weight[s][k] > 0:
                    anchor[s] = pelvis[k - 1] + ankle[s]
                    anchor[s][1] = ANKLE_HEIGHT
        pelvis[k] = sum(weight[s][k] * (anchor[s] - ankle[s]) for s in "rl")
    # The legs' angles do not close the loop through both feet in double support, and the
    # blend there moves the pelvis abruptly: keep the path's progression and its first harmonic
    # of the step (fore-aft, vertical) and of the stride (lateral), each of a walk's size (1, 2
    # and 3 cm at most), a smooth walk on which the stance feet slip a little.
    pelvis = np.column_stack([smooth(t, pelvis[:, 0], STRIDE / 2, True, 0.01),
                              smooth(t, pelvis[:, 1], STRIDE / 2, False, 0.02),
                              smooth(t, pelvis[:, 2], STRIDE, False, 0.03)])

    # Velocities and accelerations on the grid: the angles' and the pelvis's, by differences.
    columns = {n: (pelvis[:, "xyz".index(n[-1])] if n in ("pelvis_tx", "pelvis_ty", "pelvis_tz")
                   else np.radians(q[n])) for n in names}
    dt = 1.0 / RATE
    speed = {n: np.gradient(columns[n], dt, edge_order=2) for n in names}
    accel = {n: np.gradient(speed[n], dt, edge_order=2) for n in names}

    order = model.getCoordinateNamesInMultibodyTreeOrder()
    tree = [order.getElt(i) for i in range(order.size())]
    solver = osim.InverseDynamicsSolver(model)
    pelvis_body = bodies.get("pelvis")
    residual_rows = [tree.index(n) for n in ("pelvis_tilt", "pelvis_list", "pelvis_rotation",
                                              "pelvis_tx", "pelvis_ty", "pelvis_tz")]
    n_bodies = bodies.getSize() + 1
    zero_sv = osim.SpatialVec(osim.Vec3(0, 0, 0), osim.Vec3(0, 0, 0))
    mobility = osim.Vector(len(tree), 0.0)
    rng = np.random.default_rng(2392)
    grf = []
    for k in range(0, len(t), GRF_EVERY):
        for n in names:
            c = coords.get(n)
            c.setValue(state, columns[n][k], False)
            c.setSpeedValue(state, speed[n][k])
        model.realizeVelocity(state)
        acc = osim.Vector(len(tree), 0.0)
        for i, n in enumerate(tree):
            acc.set(i, accel[n][k])
        free = solver.solve(state, acc)
        residual = np.array([free.get(i) for i in residual_rows])
        # What a unit wrench on the pelvis (about its origin, ground axes) does to them.
        none = osim.VectorOfSpatialVec(n_bodies, zero_sv)
        base = solver.solve(state, acc, mobility, none)
        unit = np.zeros((6, 6))
        index = int(pelvis_body.getMobilizedBodyIndex())
        for j in range(6):
            e = np.eye(6)[j]
            applied = osim.VectorOfSpatialVec(n_bodies, zero_sv)
            applied.set(index, osim.SpatialVec(osim.Vec3(*e[:3]), osim.Vec3(*e[3:])))
            with_unit = solver.solve(state, acc, mobility, applied)
            unit[:, j] = [with_unit.get(i) - base.get(i) for i in residual_rows]
        # The wrench (moment about the pelvis origin, force) that leaves no residual.
        wrench = np.linalg.solve(unit, -residual)
        o = vec(pelvis_body.getPositionInGround(state))
        force = wrench[3:]
        moment = wrench[:3] + np.cross(o, force)  # about the ground origin
        cop = np.array([moment[2] / force[1], 0.0, -moment[0] / force[1]])
        free_moment = moment - np.cross(cop, force)
        row = [t[k]]
        for s in "rl":
            share = weight[s][k]
            f, p, m = share * force, cop.copy(), share * free_moment
            if share > 0:
                f = f + rng.normal(0, 2.0, 3)
                p = p + np.array([1, 0, 1]) * rng.normal(0, 0.001, 3)
                m = m - np.cross(p - cop, f)  # the same moment about the noisy point
                m[0] = m[2] = 0.0
            else:
                f, p, m = np.zeros(3), np.zeros(3), np.zeros(3)
            row += list(f) + list(p) + list(m)
        grf.append(row)

    def storage(path, labels, rows, in_degrees):
        with open(path, "w") as fh:
            fh.write(f"{os.path.basename(path)}\nversion=1\nnRows={len(rows)}\nnColumns={len(labels)}\n")
            fh.write(f"inDegrees={'yes' if in_degrees else 'no'}\nendheader\n")
            fh.write("\t".join(labels) + "\n")
            for r in rows:
                fh.write("\t".join(f"{v:.8f}" if i == 0 else f"{v:.10g}" for i, v in enumerate(r)) + "\n")

    rows = []
    for k in range(0, len(t), MOTION_EVERY):
        rows.append([t[k]] + [np.degrees(columns[n][k]) if n not in ("pelvis_tx", "pelvis_ty", "pelvis_tz")
                              else columns[n][k] for n in names])
    storage(os.path.join(out, "walk_ik.mot"), ["time"] + names, rows, True)
    labels = ["time"]
    for prefix in ("", "1_"):
        for kind in ("ground_force_v", "ground_force_p", "ground_torque_"):
            labels += [f"{prefix}{kind}{a}" for a in "xyz"]
    storage(os.path.join(out, "walk_grf.mot"), labels, grf, False)
    loads = osim.ExternalLoads()
    for k, (prefix, body) in enumerate([("", "calcn_r"), ("1_", "calcn_l")]):
        f = osim.ExternalForce()
        f.setName(f"plate{k + 1}")
        f.set_applied_to_body(body)
        f.set_force_expressed_in_body("ground")
        f.set_point_expressed_in_body("ground")
        f.set_force_identifier(f"{prefix}ground_force_v")
        f.set_point_identifier(f"{prefix}ground_force_p")
        f.set_torque_identifier(f"{prefix}ground_torque_")
        loads.cloneAndAppend(f)
    loads.setDataFileName("walk_grf.mot")
    loads.printToXML(os.path.join(out, "external_loads.xml"))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "walk"))

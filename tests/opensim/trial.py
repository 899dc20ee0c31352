"""A synthetic walking trial of an OpenSim model, and OpenSim 4.6's InverseDynamicsTool on it
(tests/opensim.rs).

    python trial.py MODEL.osim OUT_DIR

Writes OUT_DIR/walk_ik.mot (every coordinate for 1.2 s at 100 Hz: smooth periodic motions of
walking's size, angles in degrees), walk_grf.mot (two force plates at 600 Hz: smooth vertical
and shear forces, moving centres of pressure on the plane y = 0, free moments) and
external_loads.xml (the plates on calcn_r and calcn_l, in ground); then runs the tool with the
published setups' 6 Hz cutoff, muscles excluded, and writes OUT_DIR/id.sto.
"""
import os
import sys

import numpy as np
import opensim as osim


def storage(path, labels, time, columns, in_degrees):
    with open(path, "w") as f:
        f.write(f"{os.path.basename(path)}\nversion=1\nnRows={len(time)}\nnColumns={len(labels) + 1}\n")
        f.write(f"inDegrees={'yes' if in_degrees else 'no'}\nendheader\n")
        f.write("\t".join(["time"] + labels) + "\n")
        for k, t in enumerate(time):
            f.write("\t".join([f"{t:.6f}"] + [f"{c[k]:.10g}" for c in columns]) + "\n")


def main(model_path, out):
    osim.Logger.setLevelString("error")
    osim.Logger.removeFileSink()  # no opensim.log in the working folder
    model = osim.Model(model_path)
    model.initSystem()
    coords = model.getCoordinateSet()
    names = [coords.get(i).getName() for i in range(coords.getSize())]
    t = np.arange(0, 1.2 + 1e-9, 0.01)
    w = 2 * np.pi / 1.1
    columns = []
    for i, n in enumerate(names):
        c = coords.get(n)
        rotational = c.getMotionType() == 1
        phase = 0.7 * i
        if n == "pelvis_tx":
            x = 1.2 * t
        elif n == "pelvis_ty":
            x = 0.95 + 0.02 * np.sin(2 * w * t)
        elif rotational:
            x = 20 * np.sin(w * t + phase) + 5 * np.sin(2 * w * t + 2 * phase)  # degrees
        else:
            x = 0.01 * np.sin(w * t + phase)
        columns.append(x)
    storage(os.path.join(out, "walk_ik.mot"), names, t, columns, True)
    tg = np.arange(0, 1.2 + 1e-9, 1 / 600)
    grf_labels, grf_cols = [], []
    for k, prefix in enumerate(["", "1_"]):
        s = np.sin(w * tg + np.pi * k)
        fy = 400 + 300 * s
        fx, fz = 60 * np.sin(2 * w * tg + k), 20 * np.cos(w * tg + k)
        px, pz = 0.3 + 1.2 * tg * 0.5 + 0.05 * s, 0.1 * (1 - 2 * k) + 0.01 * s
        for axis, v in zip("xyz", [fx, fy, fz]):
            grf_labels.append(f"{prefix}ground_force_v{axis}")
            grf_cols.append(v)
        for axis, v in zip("xyz", [px, 0 * tg, pz]):
            grf_labels.append(f"{prefix}ground_force_p{axis}")
            grf_cols.append(v)
        for axis, v in zip("xyz", [0 * tg, 3 * s, 0 * tg]):
            grf_labels.append(f"{prefix}ground_torque_{axis}")
            grf_cols.append(v)
    storage(os.path.join(out, "walk_grf.mot"), grf_labels, tg, grf_cols, False)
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
    tool = osim.InverseDynamicsTool()
    tool.setModel(model)
    tool.setCoordinatesFileName(os.path.join(out, "walk_ik.mot"))
    tool.setExternalLoadsFileName(os.path.join(out, "external_loads.xml"))
    tool.setLowpassCutoffFrequency(6.0)
    tool.setStartTime(0.0)
    tool.setEndTime(1.2)
    excluded = osim.ArrayStr()
    excluded.append("Muscles")
    tool.setExcludedForces(excluded)
    tool.setResultsDir(out)
    tool.setOutputGenForceFileName("id.sto")
    if not tool.run():
        sys.exit("the InverseDynamicsTool failed")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])

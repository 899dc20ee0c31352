"""OpenSim 4.6 beside `gaitgen analyse` on the published Gait2392 walking trial (not part of CI):
the InverseDynamicsTool and gaitgen timed as whole processes, and OpenSim's own ZMP from the
kinematics against the measured COP, window by window, beside gaitgen's.

    bash benches/peers/run_opensim.sh [--rounds N] [--models DIR]

The trial is opensim-org/opensim-models' Pipelines/Gait2392_Simbody (subject01_simbody.osim,
subject01_walk1_ik.mot, subject01_walk1_grf.mot and .xml, commit 20a888b), read from DIR (a
checkout or a bare mirror) or downloaded. It ships with no terms of its own and is not
redistributed here. Writes WORK/opensim_walk.json.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
import urllib.request

import numpy as np

COMMIT = "20a888b9655e73fb84963d6e03eee3752cf6074b"
FILES = {
    "model.osim": "Pipelines/Gait2392_Simbody/OutputReference/subject01_simbody.osim",
    "walk_ik.mot": "Pipelines/Gait2392_Simbody/subject01_walk1_ik.mot",
    "subject01_walk1_grf.mot": "Pipelines/Gait2392_Simbody/subject01_walk1_grf.mot",
    "loads.xml": "Pipelines/Gait2392_Simbody/subject01_walk1_grf.xml",
}
SPAN = (0.5, 2.5)  # every frame with ground reactions
TOOL = """
import sys, opensim as osim
osim.Logger.setLevelString("error"); osim.Logger.removeFileSink()
d, a, b = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
tool = osim.InverseDynamicsTool()
model = osim.Model(d + "/model.osim")  # kept alive: the tool holds a reference
tool.setModel(model)
tool.setCoordinatesFileName(d + "/walk_ik.mot")
tool.setExternalLoadsFileName(d + "/loads.xml")
tool.setLowpassCutoffFrequency(6.0)
tool.setStartTime(a); tool.setEndTime(b)
ex = osim.ArrayStr(); ex.append("Muscles"); tool.setExcludedForces(ex)
tool.setResultsDir(d); tool.setOutputGenForceFileName("opensim_id.sto")
sys.exit(0 if tool.run() else 1)
"""


def fetch(models, work):
    for name, path in FILES.items():
        out = os.path.join(work, name)
        if os.path.exists(out):
            continue
        if models and os.path.isdir(os.path.join(models, "objects")):
            data = subprocess.run(["git", "--git-dir", models, "show", f"HEAD:{path}"],
                                  check=True, capture_output=True).stdout
        elif models:
            data = open(os.path.join(models, path), "rb").read()
        else:
            url = f"https://raw.githubusercontent.com/opensim-org/opensim-models/{COMMIT}/{path}"
            data = urllib.request.urlopen(url).read()
        open(out, "wb").write(data)


def timed(command, rounds):
    seconds = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True)
        seconds.append(time.perf_counter() - t0)
    return seconds


def opensim_zmp(work, windows):
    """OpenSim's ZMP from the kinematics (the ID tool's 6 Hz filter and fifth-order GCV splines;
    the wrench on the pelvis that zeroes its six generalized forces) and the plates' COP, RMS
    distance per window."""
    import opensim as osim
    osim.Logger.setLevelString("error")
    osim.Logger.removeFileSink()
    model = osim.Model(os.path.join(work, "model.osim"))
    for force in model.getForceSet():
        force.set_appliesForce(False)
    state = model.initSystem()
    coords = model.getCoordinateSet()
    names = [coords.get(i).getName() for i in range(coords.getSize())]
    table = osim.TimeSeriesTable(os.path.join(work, "walk_ik.mot"))
    for n in names:
        if coords.get(n).getMotionType() == 1:
            col = table.updDependentColumn(n)
            for i in range(col.size()):
                col[i] = np.radians(col[i])
    osim.TableUtilities.filterLowpass(table, 6.0, True)  # in place, padded as the tool pads
    filtered = table
    labels = osim.StdVectorString()
    for n in names:
        labels.append(n)
    splines = osim.GCVSplineSet(filtered, labels, 5, 0.0)
    grf = osim.TimeSeriesTable(os.path.join(work, "subject01_walk1_grf.mot"))
    gt = np.array(grf.getIndependentColumn())
    col = lambda n: np.array(grf.getDependentColumn(n).to_numpy())
    order = model.getCoordinateNamesInMultibodyTreeOrder()
    tree = [order.getElt(i) for i in range(order.size())]
    rows = [tree.index(n) for n in ("pelvis_tilt", "pelvis_list", "pelvis_rotation",
                                    "pelvis_tx", "pelvis_ty", "pelvis_tz")]
    solver = osim.InverseDynamicsSolver(model)
    pelvis = model.getBodySet().get("pelvis")
    nb = model.getBodySet().getSize() + 1
    zero = osim.SpatialVec(osim.Vec3(0, 0, 0), osim.Vec3(0, 0, 0))
    mobility = osim.Vector(len(tree), 0.0)
    d0, d1, d2 = osim.StdVectorInt(), osim.StdVectorInt([0]), osim.StdVectorInt([0, 0])
    out = []
    for (a, b) in windows:
        times = [t for t in table.getIndependentColumn() if a - 1e-9 <= t <= b + 1e-9]
        d2s = []
        for t in times:
            x = osim.Vector(1, t)
            acc = osim.Vector(len(tree), 0.0)
            for n in names:
                s = splines.get(n)
                coords.get(n).setLocked(state, False)
                coords.get(n).setValue(state, s.calcValue(x), False)
                coords.get(n).setSpeedValue(state, s.calcDerivative(d1, x))
            model.realizeVelocity(state)
            for i, n in enumerate(tree):
                acc.set(i, splines.get(n).calcDerivative(d2, x))
            free = solver.solve(state, acc)
            residual = np.array([free.get(i) for i in rows])
            base = solver.solve(state, acc, mobility, osim.VectorOfSpatialVec(nb, zero))
            unit = np.zeros((6, 6))
            for j in range(6):
                e = np.eye(6)[j]
                applied = osim.VectorOfSpatialVec(nb, zero)
                applied.set(int(pelvis.getMobilizedBodyIndex()),
                            osim.SpatialVec(osim.Vec3(*e[:3]), osim.Vec3(*e[3:])))
                w = solver.solve(state, acc, mobility, applied)
                unit[:, j] = [w.get(i) - base.get(i) for i in rows]
            wrench = np.linalg.solve(unit, -residual)
            o = pelvis.getPositionInGround(state)
            o = np.array([o.get(i) for i in range(3)])
            f = wrench[3:]
            m = wrench[:3] + np.cross(o, f)
            zmp = np.array([m[2] / f[1], -m[0] / f[1]])  # x, z on the floor y = 0
            force, moment = np.zeros(3), np.zeros(3)
            for p in ("", "1_"):
                v = np.array([np.interp(t, gt, col(f"{p}ground_force_v{k}")) for k in "xyz"])
                q = np.array([np.interp(t, gt, col(f"{p}ground_force_p{k}")) for k in "xyz"])
                tq = np.array([np.interp(t, gt, col(f"{p}ground_torque_{k}")) for k in "xyz"])
                force += v
                moment += np.cross(q, v) + tq
            cop = np.array([moment[2] / force[1], -moment[0] / force[1]])
            d2s.append(float(np.sum((zmp - cop) ** 2)))
        out.append(float(np.sqrt(np.trapezoid(d2s, times) / (times[-1] - times[0]))))
    return out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--work", required=True)
    parser.add_argument("--repo", required=True)
    parser.add_argument("--models", default=os.environ.get("OPENSIM_MODELS"))
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    work = os.path.join(args.work, "opensim_walk")
    os.makedirs(work, exist_ok=True)
    fetch(args.models, work)
    gaitgen = os.path.join(args.repo, "target", "release", "gaitgen")
    ours = [gaitgen, "analyse", "--model", f"{work}/model.osim", "--motion", f"{work}/walk_ik.mot",
            "--loads", f"{work}/loads.xml", "--time", f"{SPAN[0]}:{SPAN[1]}", "--out", f"{work}/gaitgen"]
    # First use: an empty model cache (the model read whole, its cache entry written).
    cache = os.path.join(work, "model-cache")
    shutil.rmtree(cache, ignore_errors=True)
    os.environ["GAITGEN_CACHE"] = cache
    first = timed(ours, 1)[0]
    tool = [sys.executable, "-c", TOOL, work, str(SPAN[0]), str(SPAN[1])]
    theirs, mine = [], []
    for _ in range(args.rounds):  # alternating, one clock
        theirs += timed(tool, 1)
        mine += timed(ours + ["--no-figures"], 1)
    summary = json.load(open(f"{work}/gaitgen/summary.json"))
    windows = [(w["start_time"], w["end_time"]) for w in summary["windows"]]
    opensim = opensim_zmp(work, windows)
    result = {
        "opensim_tool_s": theirs, "gaitgen_s": mine, "gaitgen_first_s": first,
        "ratio_median": statistics.median(theirs) / statistics.median(mine),
        "windows": [dict(w["measures"], stance=w["stance"], start=w["start_time"], end=w["end_time"],
                         opensim_zmp_cop_rms=o) for w, o in zip(summary["windows"], opensim)],
    }
    json.dump(result, open(os.path.join(args.work, "opensim_walk.json"), "w"), indent=1)
    print(f"OpenSim InverseDynamicsTool, whole process: median {statistics.median(theirs):.3f} s")
    print(f"gaitgen analyse --no-figures, whole process: median {statistics.median(mine) * 1e3:.1f} ms "
          f"(first run, with figures: {first * 1e3:.1f} ms)")
    print(f"ratio of medians: {result['ratio_median']:.0f}x")
    print("window  stance   PGM    DGM(ZMP) DGM(COP) dbar(cm) MoS AP(cm) MoS ML(cm) ZMP-COP(cm) OpenSim ZMP-COP(cm)")
    for w in result["windows"]:
        print(f"{w['start']:.2f}-{w['end']:.2f} {w['stance']:8} {w['pgm']:.3f}  {w['dgm_zmp']:.3f}    "
              f"{w['dgm_cop']:.3f}    {100 * w['dbar_zmp']:.2f}    {100 * w['mos_ap_min']:.2f}     "
              f"{100 * w['mos_ml_min']:.2f}       {100 * w['zmp_cop_rms']:.2f}        "
              f"{100 * w['opensim_zmp_cop_rms']:.2f}")


if __name__ == "__main__":
    main()

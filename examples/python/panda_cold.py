"""Panda, 10,000 random poses, nik's learned cold start from Python,
every answer checked by Pinocchio.

    pip install ./python pin example-robot-data   # matplotlib too, for the picture
    python examples/python/panda_cold.py [--model panda.nikm] [--out DIR]

Without --model it first learns a Panda pose model with a cold-start table
(`nik.train(..., cold_start=True)`, about a minute on 2 cores; the table,
not the small network, is what `cold` starts from) and saves it to
DIR/panda.nikm. Poses are the FK of uniform random joints, so every one is
reachable; the tolerance is 1e-5 m / 1e-4 rad, as in docs/BENCHMARKS.md.
"""

import argparse
import glob
import os
import sys
import time

import numpy as np

import nik


def panda_urdf():
    """example-robot-data's Panda URDF (pip package example-robot-data)."""
    for p in sys.path:
        found = glob.glob(os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots",
                                       "panda_description", "urdf", "panda.urdf"))
        if found:
            return found[0]
    sys.exit("panda_cold.py: example-robot-data is not installed (pip install example-robot-data)")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", help="a Panda pose model with a cold-start table (default: learn one)")
    ap.add_argument("--out", default="panda-cold-out", help="folder for the model and the picture")
    ap.add_argument("--n", type=int, default=10_000, help="poses")
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    urdf = panda_urdf()
    arm = nik.Robot.from_urdf(urdf, tip="panda_hand_tcp")
    print(f"{arm!r}\n  from {urdf}")

    if args.model:
        model = nik.Model.load(args.model)
    else:
        t0 = time.perf_counter()
        data = nik.dataset(arm, random=20_000, samples=2, pose=True, seed=0)
        model = nik.train(arm, data, epochs=5, cold_start=True,
                          progress=lambda r: print(f"  epoch {r['epoch']}: val joint MAE "
                                                   f"{r['val_mae_rad']:.4f} rad", flush=True))
        path = os.path.join(args.out, "panda.nikm")
        model.save(path)
        print(f"learned {model!r} in {time.perf_counter() - t0:.1f} s -> {path}")

    rng = np.random.default_rng(args.seed)
    lim = arm.limits
    q_true = lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random((args.n, arm.dof))
    positions, orientations = arm.fk(q_true)

    t0 = time.perf_counter()
    r = arm.ik(positions, orientations, solver="cold", model=model, tolerance=1e-5, orientation_tolerance=1e-4)
    wall = time.perf_counter() - t0
    print(f"cold IK: {int(r.converged.sum())} of {len(r)} converged ({100 * r.success_rate:.2f} %) in "
          f"{wall * 1e3:.0f} ms on all cores ({len(r) / wall:,.0f} poses/s); median solve {np.median(r.us):.1f} µs, "
          f"p99 {np.percentile(r.us, 99):.0f} µs")
    stages = {s: r.solver_stage.count(s) for s in sorted(set(filter(None, r.solver_stage)))}
    print(f"  answered by stage: {stages}")

    # Pinocchio, an independent FK, judges every answer.
    import pinocchio as pin

    pm = pin.buildModelFromUrdf(urdf)
    pd = pm.createData()
    fid = pm.getFrameId("panda_hand_tcp", pin.FrameType.BODY)
    idx = [pm.joints[pm.getJointId(n)].idx_q for n in arm.joint_names]
    err_m = np.empty(len(r))
    err_rad = np.empty(len(r))
    for k in range(len(r)):
        x = pin.neutral(pm)
        x[idx] = r.joints[k]
        pin.forwardKinematics(pm, pd, x)
        pin.updateFramePlacements(pm, pd)
        m = pd.oMf[fid]
        err_m[k] = np.linalg.norm(m.translation - positions[k])
        x_, y, z, w = orientations[k]
        target = pin.Quaternion(w, x_, y, z).toRotationMatrix()
        err_rad[k] = np.linalg.norm(pin.log3(target.T @ m.rotation))
    ok = r.converged
    agree = np.all((err_m[ok] <= 1e-5) & (err_rad[ok] <= 1e-4))
    print(f"Pinocchio: converged answers within 1e-5 m / 1e-4 rad: {agree}; worst converged "
          f"{err_m[ok].max():.2e} m, {err_rad[ok].max():.2e} rad; nik's residuals equal Pinocchio's to "
          f"{np.abs(err_m - r.residual_m).max():.1e} m")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no histogram (pip install matplotlib)")
        return
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.hist(np.log10(np.maximum(err_m, 1e-16)), bins=60, color="#3b6ea8")
    ax.axvline(-5, color="k", ls="--", lw=1, label="tolerance 1e-5 m")
    ax.set_xlabel("log10 position error by Pinocchio (m)")
    ax.set_ylabel("poses")
    ax.set_title(f"Panda, {len(r):,} random poses, nik cold IK")
    ax.legend()
    fig.tight_layout()
    png = os.path.join(args.out, "panda-cold-errors.png")
    fig.savefig(png, dpi=120)
    print(f"histogram -> {png}")


if __name__ == "__main__":
    main()

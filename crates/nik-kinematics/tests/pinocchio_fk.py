"""Pinocchio, the independent FK oracle of tests/pinocchio.rs.

  python3 pinocchio_fk.py robots-dir        -> prints example-robot-data's robots folder
  python3 pinocchio_fk.py fk IN OUT         -> the tip pose of every query in IN

IN holds blocks of lines:
  urdf PATH
  tip LINK
  joints NAME...
  q V...            (one line per joint vector, radians / metres)
OUT gets one line per q: `x y z r00 r01 r02 r10 r11 r12 r20 r21 r22`, the pose
of the tip link's frame (Pinocchio's BODY frame of that link, after
forwardKinematics and updateFramePlacements) in the root link's frame,
then the 6 x n frame Jacobian row-major (computeFrameJacobian,
LOCAL_WORLD_ALIGNED: linear rows, then angular; one column per named joint).
Joints not named stay at Pinocchio's neutral configuration; continuous
joints (nq = 2) get (cos q, sin q).
"""

import glob
import os
import sys

import numpy as np
import pinocchio as pin


def robots_dir():
    for p in sys.path:
        d = os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots")
        if os.path.isdir(d):
            return d
    for d in glob.glob(os.path.join(sys.prefix, "**", "example-robot-data", "robots"), recursive=True):
        return d
    sys.exit("pinocchio_fk.py: example-robot-data is not installed (pip install example-robot-data)")


def fk(inp, out):
    lines = [l.split() for l in open(inp) if l.strip()]
    res = []
    model = data = fid = names = None
    for parts in lines:
        key, rest = parts[0], parts[1:]
        if key == "urdf":
            model = pin.buildModelFromUrdf(rest[0])
            data = model.createData()
        elif key == "tip":
            if not model.existFrame(rest[0], pin.FrameType.BODY):
                sys.exit(f"pinocchio_fk.py: no BODY frame {rest[0]}")
            fid = model.getFrameId(rest[0], pin.FrameType.BODY)
        elif key == "joints":
            names = rest
            for n in names:
                if not model.existJointName(n):
                    sys.exit(f"pinocchio_fk.py: no joint {n}")
        elif key == "q":
            vals = [float(v) for v in rest]
            assert len(vals) == len(names)
            q = pin.neutral(model)
            for n, v in zip(names, vals):
                j = model.joints[model.getJointId(n)]
                if j.nq == 1:
                    q[j.idx_q] = v
                elif j.nq == 2:
                    q[j.idx_q] = np.cos(v)
                    q[j.idx_q + 1] = np.sin(v)
                else:
                    sys.exit(f"pinocchio_fk.py: joint {n} has nq = {j.nq}")
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            m = data.oMf[fid]
            jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
            cols = [model.joints[model.getJointId(n)].idx_v for n in names]
            nums = list(m.translation) + list(np.asarray(m.rotation).reshape(9))
            nums += list(np.asarray(jac)[:, cols].reshape(6 * len(names)))
            res.append(" ".join(repr(float(v)) for v in nums))
        else:
            sys.exit(f"pinocchio_fk.py: bad line {parts}")
    with open(out, "w") as f:
        f.write("\n".join(res) + "\n")
    print(f"pinocchio {pin.__version__}: {len(res)} poses")


if __name__ == "__main__":
    if sys.argv[1] == "robots-dir":
        print(robots_dir())
    elif sys.argv[1] == "fk":
        fk(sys.argv[2], sys.argv[3])
    else:
        sys.exit(__doc__)

"""coal through Pinocchio's geometry model: the independent collision oracle
of tests/coal.rs.

  python3 coal_collide.py robots-dir     -> prints example-robot-data's robots folder
  python3 coal_collide.py run IN OUT     -> answers the queries of IN

IN holds lines:
  urdf PATH              the URDF (its <collision> elements; package:// meshes
                         resolved by Pinocchio against PACKAGE_DIRS)
  packages DIR...        package folders (optional; before `urdf`)
  srdf PATH              optional: removeCollisionPairs with this SRDF
  hull 1|0               1: every mesh replaced by its convex hull, as nik
                         does (coal.Convex.convexHull, qhull, of the mesh's
                         vertices: not BVHModel.buildConvexRepresentation,
                         whose Convex keeps every vertex and whose GJK then
                         misses the closest points: UR5 base_link/upper_arm
                         at q = 0, 0.088 m where the hulls are 0.0143 m
                         apart); 0: the exact mesh (BVH of triangles)
  joints NAME...         the joints q sets (the rest stay at neutral)
  pairs A B [A B ...]    the link pairs to measure (each pair: every geometry
                         object of link A against every one of link B);
                         `pairs srdf`: all pairs Pinocchio keeps
                         (addAllCollisionPairs, then the SRDF's removed)
  box|sphere|cylinder .. an obstacle in the base frame (see `obstacle()`),
                         measured against every link
  q V...                 one configuration
OUT gets, for `pairs`, one line `pairs A B A B ...` (Pinocchio's pairs by
link name, each once); then per q one line of signed distances (m; negative:
penetration, coal's EPA), one per pair in order, then one per obstacle and
link (links in the order of the `links` line written first).
"""

import os
import sys
import warnings

import numpy as np
import pinocchio as pin
import coal

# The one lookup of example-robot-data's robots, pinocchio_fk.py's.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../nik-kinematics/tests"))
from pinocchio_fk import robots_dir  # noqa: E402

# BVHModel.vertices(i) is deprecated in coal 3 but the one per-vertex accessor.
warnings.simplefilter("ignore", DeprecationWarning)


def link_of(model, geom):
    return model.frames[geom.parentFrame].name


def obstacle(parts):
    """`box SX SY SZ X Y Z QX QY QZ QW`, `sphere R X Y Z`,
    `cylinder R L X Y Z QX QY QZ QW` (sizes full, cylinder along z)."""
    kind, v = parts[0], [float(x) for x in parts[1:]]
    if kind == "box":
        shape, pose = coal.Box(v[0], v[1], v[2]), v[3:]
    elif kind == "sphere":
        shape, pose = coal.Sphere(v[0]), v[1:] + [0, 0, 0, 1]
    else:
        shape, pose = coal.Cylinder(v[0], v[1]), v[2:]
    q = pin.Quaternion(pose[6], pose[3], pose[4], pose[5])
    q.normalize()
    return shape, coal.Transform3s(q.matrix(), np.array(pose[:3]))


def run(inp, out):
    lines = [l.split() for l in open(inp) if l.strip()]
    res = []
    packages = []
    model = gm = gd = data = names = None
    srdf = None
    hull = False
    pair_ids = []  # per link pair: list of (geom a, geom b)
    obstacles = []
    links = []
    for parts in lines:
        key, rest = parts[0], parts[1:]
        if key == "packages":
            packages = rest
        elif key == "urdf":
            urdf = rest[0]
        elif key == "srdf":
            srdf = rest[0]
        elif key == "hull":
            hull = rest[0] == "1"
            model = pin.buildModelFromUrdf(urdf)
            gm = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.COLLISION, package_dirs=packages)
            if hull:
                for g in gm.geometryObjects:
                    if isinstance(g.geometry, coal.BVHModelBase):
                        m = g.geometry
                        pts = [np.array(m.vertices(k)) for k in range(m.num_vertices)]
                        g.geometry = coal.Convex.convexHull(pts, False, None)
            data = model.createData()
            links = []
            for g in gm.geometryObjects:
                if link_of(model, g) not in links:
                    links.append(link_of(model, g))
            res.append("links " + " ".join(links))
        elif key == "joints":
            names = rest
            for n in names:
                if not model.existJointName(n):
                    sys.exit(f"coal_collide.py: no joint {n}")
        elif key == "pairs":
            if rest == ["srdf"]:
                gm.addAllCollisionPairs()
                if srdf:
                    pin.removeCollisionPairs(model, gm, srdf)
                seen = []
                for cp in gm.collisionPairs:
                    a = link_of(model, gm.geometryObjects[cp.first])
                    b = link_of(model, gm.geometryObjects[cp.second])
                    key2 = tuple(sorted((a, b)))
                    if key2 not in seen:
                        seen.append(key2)
                res.append("pairs " + " ".join(f"{a} {b}" for a, b in seen))
                continue
            by_link = {}
            for i, g in enumerate(gm.geometryObjects):
                by_link.setdefault(link_of(model, g), []).append(i)
            for a, b in zip(rest[0::2], rest[1::2]):
                if a not in by_link or b not in by_link:
                    sys.exit(f"coal_collide.py: no collision geometry on {a} or {b}")
                pair_ids.append([(i, j) for i in by_link[a] for j in by_link[b]])
        elif key in ("box", "sphere", "cylinder"):
            obstacles.append(obstacle(parts))
        elif key == "q":
            vals = [float(v) for v in rest]
            q = pin.neutral(model)
            for n, v in zip(names, vals):
                j = model.joints[model.getJointId(n)]
                if j.nq == 1:
                    q[j.idx_q] = v
                else:
                    q[j.idx_q] = np.cos(v)
                    q[j.idx_q + 1] = np.sin(v)
            pin.forwardKinematics(model, data, q)
            if gd is None:
                gd = pin.GeometryData(gm)
            pin.updateGeometryPlacements(model, data, gm, gd)
            req = coal.DistanceRequest()
            req.gjk_tolerance = 1e-10
            req.epa_tolerance = 1e-10
            dists = []
            for ids in pair_ids:
                best = np.inf
                for i, j in ids:
                    r = coal.DistanceResult()
                    d = coal.distance(
                        gm.geometryObjects[i].geometry, gd.oMg[i],
                        gm.geometryObjects[j].geometry, gd.oMg[j], req, r)
                    best = min(best, d)
                dists.append(best)
            for shape, tf in obstacles:
                for link in links:
                    best = np.inf
                    for i, g in enumerate(gm.geometryObjects):
                        if link_of(model, g) != link:
                            continue
                        r = coal.DistanceResult()
                        d = coal.distance(g.geometry, gd.oMg[i], shape, tf, req, r)
                        best = min(best, d)
                    dists.append(best)
            res.append(" ".join(repr(float(d)) for d in dists))
        else:
            sys.exit(f"coal_collide.py: bad line {parts}")
    with open(out, "w") as f:
        f.write("\n".join(res) + "\n")


if __name__ == "__main__":
    if sys.argv[1:2] == ["robots-dir"]:
        print(robots_dir())
    elif sys.argv[1:2] == ["run"] and len(sys.argv) == 4:
        run(sys.argv[2], sys.argv[3])
    else:
        sys.exit(__doc__)

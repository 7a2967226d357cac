//! The SPEC 4 paths: the U3/V3 frame, circles, ellipses and stars by their
//! formulas.

use super::*;

// ---------------------------------------------------------------- SPEC paths

struct Ring {
    robot: &'static str,
    shape: Shape,
    c: Vec3,
    a: f64,
    b: f64,
    u: Vec3,
    v: Vec3,
}

fn rings() -> Vec<Ring> {
    let (ex, ey, ez) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    vec![
        Ring {
            robot: "sim",
            shape: Shape::Circle,
            c: [0.0, 0.30, 0.0],
            a: 0.08,
            b: 0.08,
            u: ex,
            v: ez,
        },
        Ring {
            robot: "sim",
            shape: Shape::Ellipse,
            c: [0.0, 0.28, 0.05],
            a: 0.10,
            b: 0.05,
            u: U3,
            v: V3,
        },
        Ring {
            robot: "real",
            shape: Shape::Circle,
            c: [0.06, -0.06, 0.25],
            a: 0.05,
            b: 0.05,
            u: ex,
            v: ey,
        },
        Ring {
            robot: "real",
            shape: Shape::Ellipse,
            c: [0.06, -0.06, 0.25],
            a: 0.06,
            b: 0.03,
            u: U3,
            v: V3,
        },
    ]
}

#[test]
fn u3_v3_are_orthonormal() {
    assert!((dot(U3, U3) - 1.0).abs() < 1e-15);
    assert!((dot(V3, V3) - 1.0).abs() < 1e-15);
    assert!(dot(U3, V3).abs() < 1e-15);
}

#[test]
fn circles_and_ellipses_follow_the_spec_formula() {
    for r in rings() {
        let path = spec_path(r.robot, r.shape).unwrap();
        assert_eq!(path.points.len(), 400);
        assert!(path.closed);
        assert_eq!(path.name, r.shape.to_string());
        let normal = [
            r.u[1] * r.v[2] - r.u[2] * r.v[1],
            r.u[2] * r.v[0] - r.u[0] * r.v[2],
            r.u[0] * r.v[1] - r.u[1] * r.v[0],
        ];
        for (k, p) in path.points.iter().enumerate() {
            let d = sub(*p, r.c);
            // In the plane, and at the SPEC parameter s = k / N.
            assert!(dot(d, normal).abs() < 1e-15, "{} {k}", r.robot);
            let (x, y) = (dot(d, r.u), dot(d, r.v));
            let t = TAU * k as f64 / 400.0;
            assert!((x - r.a * t.cos()).abs() < 1e-15 && (y - r.b * t.sin()).abs() < 1e-15);
            // The implicit equation of the ellipse (circle when a = b).
            assert!(((x / r.a).powi(2) + (y / r.b).powi(2) - 1.0).abs() < 1e-12);
        }
        // The semi-axes lie along u (s = 0) and v (s = 1/4).
        assert!(
            distance(
                path.points[0],
                std::array::from_fn(|i| r.c[i] + r.a * r.u[i])
            ) < 1e-15
        );
        assert!(
            distance(
                path.points[100],
                std::array::from_fn(|i| r.c[i] + r.b * r.v[i])
            ) < 1e-15
        );
        // Closed: from the last point back to the first is one ordinary step.
        let step = distance(path.points[0], path.points[1]);
        let wrap = distance(path.points[399], path.points[0]);
        if r.a == r.b {
            assert!((wrap - step).abs() < 1e-15);
        }
    }
    assert!(spec_path("ur5", Shape::Circle).is_none());
}

#[test]
fn stars_are_sampled_by_arc_length_from_vertex_zero() {
    let (ex, ey, ez) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    let cases = [
        ("sim", [0.02, 0.26, 0.02], 0.10, ex, ez),
        ("real", [0.06, -0.06, 0.25], 0.06, ex, ey),
    ];
    for (robot, c, outer, u, v) in cases {
        let path = spec_path(robot, Shape::Star).unwrap();
        assert_eq!(path.points.len(), 400);
        assert!(path.closed);
        let inner = 0.382 * outer;
        // Independent vertices from the SPEC sentence.
        let vertices: Vec<Vec3> = (0..10usize)
            .map(|j| {
                let ang = FRAC_PI_2 + j as f64 * PI / 5.0;
                let rad = if j.is_multiple_of(2) { outer } else { inner };
                std::array::from_fn(|i| c[i] + rad * ang.cos() * u[i] + rad * ang.sin() * v[i])
            })
            .collect();
        // First point is vertex 0, at angle pi/2: straight along v.
        assert!(distance(path.points[0], vertices[0]) < 1e-15);
        assert!(distance(path.points[0], std::array::from_fn(|i| c[i] + outer * v[i])) < 1e-15);
        // Arc-length positions of the vertices.
        let seg: Vec<f64> = (0..10)
            .map(|j| distance(vertices[j], vertices[(j + 1) % 10]))
            .collect();
        let total: f64 = seg.iter().sum();
        let mut cum = vec![0.0];
        for s in &seg {
            cum.push(cum.last().unwrap() + s);
        }
        let h = total / 400.0;
        let mut shorter = 0;
        for k in 0..400 {
            let (s0, s1) = (k as f64 * h, (k + 1) as f64 * h);
            let d = distance(path.points[k], path.points[(k + 1) % 400]);
            let vertex_inside = cum[1..10]
                .iter()
                .any(|&cv| cv > s0 + 1e-12 && cv < s1 - 1e-12);
            if vertex_inside {
                assert!(d < h, "{robot} {k}: chord {d} across a vertex");
                shorter += 1;
            } else {
                assert!((d - h).abs() < 1e-12, "{robot} {k}: {d} vs {h}");
            }
            // Every point lies on the polygon: on the segment holding its arc position.
            let j = (0..10).rev().find(|&j| cum[j] <= s0 + 1e-12).unwrap();
            let (a, b) = (vertices[j], vertices[(j + 1) % 10]);
            let t = (s0 - cum[j]) / seg[j];
            let want: Vec3 = std::array::from_fn(|i| a[i] + t * (b[i] - a[i]));
            assert!(distance(path.points[k], want) < 1e-14, "{robot} {k}");
        }
        // The ten sides are equal, so each gets 40 samples and every vertex is a sample.
        assert_eq!(shorter, 0);
        for (j, vert) in vertices.iter().enumerate() {
            assert!(
                distance(path.points[40 * j], *vert) < 1e-14,
                "{robot} vertex {j}"
            );
        }
    }
}

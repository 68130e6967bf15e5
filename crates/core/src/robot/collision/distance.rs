//! Signed distances between placed bodies and from a body to the table plane.
//!
//! Cores that are points or segments (spheres, capsules) use parry's segment–segment closest
//! points (closed form); every other pair goes through parry's query dispatcher (GJK for the
//! distance, GJK + EPA for the penetration depth when the cores overlap). The result is the
//! signed distance: positive when apart, negative by the penetration depth when overlapping.

use parry3d_f64::math::{Pose as PPose, Rot3, Vector as PVec};
use parry3d_f64::query::gjk::{GJKResult, VoronoiSimplex};
use parry3d_f64::query::{self, ClosestPoints};
use parry3d_f64::shape::{Ball, Segment, Shape, SupportMap};
use serde::Serialize;

use super::body::Core;
use crate::math::{Pose, Vec3};

/// The signed distance of two bodies (or a body and the table) and the closest points.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Separation {
    /// Signed distance (m): > 0 apart, < 0 overlapping by that depth.
    pub distance: f64,
    /// Closest point (deepest point when overlapping) on the first body, base frame.
    pub point_a: [f64; 3],
    /// Closest point on the second body (or the table), base frame.
    pub point_b: [f64; 3],
}

#[inline]
fn pv(v: &Vec3) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

#[inline]
fn arr(v: PVec) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Our pose as parry's (glam) pose.
#[inline]
pub(crate) fn to_parry(p: &Pose) -> PPose {
    let m = p.rot.as_slice();
    let mat = parry3d_f64::math::Mat3::from_cols_array(&[
        m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8],
    ]);
    PPose::from_parts(pv(&p.pos), Rot3::from_mat3(&mat).normalize())
}

/// The segment `[a, b]` of a point or segment core, base frame.
#[inline]
fn ends(core: &Core, p: &Pose) -> Option<(PVec, PVec)> {
    match core {
        Core::Point => Some((pv(&p.pos), pv(&p.pos))),
        Core::Segment { half } => {
            let z = Vec3::new(p.rot[(0, 2)], p.rot[(1, 2)], p.rot[(2, 2)]) * *half;
            Some((pv(&(p.pos - z)), pv(&(p.pos + z))))
        }
        _ => None,
    }
}

fn rounded(pa: PVec, pb: PVec, core_dist: f64, ra: f64, rb: f64) -> Separation {
    let d = pb - pa;
    let n = if core_dist > 0.0 {
        d / core_dist
    } else {
        PVec::Z
    };
    Separation {
        distance: core_dist - ra - rb,
        point_a: arr(pa + n * ra),
        point_b: arr(pb - n * rb),
    }
}

/// A core as a parry shape: points and segments become a ball of radius 0 and a segment in the
/// base frame (identity pose), every other core is its own shape at its pose.
enum ParryGeom<'a> {
    Ball(Ball),
    Segment(Segment),
    Shape(&'a dyn Shape),
}

impl ParryGeom<'_> {
    fn shape(&self) -> &dyn Shape {
        match self {
            Self::Ball(b) => b,
            Self::Segment(s) => s,
            Self::Shape(s) => *s,
        }
    }
}

fn parry_geom<'a>(c: &'a Core, p: &Pose) -> (ParryGeom<'a>, PPose) {
    match ends(c, p) {
        Some((x, y)) if x == y => (ParryGeom::Ball(Ball::new(0.0)), PPose::from_translation(x)),
        Some((x, y)) => (ParryGeom::Segment(Segment::new(x, y)), PPose::IDENTITY),
        None => (
            ParryGeom::Shape(c.shape().expect("a parry core")),
            to_parry(p),
        ),
    }
}

/// Signed distance between core `a` (rounded by `ra`, placed at `pa`) and core `b`.
pub(crate) fn separation(a: &Core, ra: f64, pa: &Pose, b: &Core, rb: f64, pb: &Pose) -> Separation {
    // Without a cap every query measures; the fallback is never taken.
    separation_within(a, ra, pa, b, rb, pb, f64::INFINITY).unwrap_or(Separation {
        distance: f64::INFINITY,
        point_a: arr(pv(&pa.pos)),
        point_b: arr(pv(&pb.pos)),
    })
}

/// [`separation`] when the signed distance may be at most `cap`, `None` when it is certainly
/// larger. GJK stops as soon as a support plane proves the cores farther apart than
/// `cap + ra + rb` (or than 0, when that is negative), instead of converging to the exact
/// distance: a pair the branch and bound cannot use costs a few support points. A measured
/// separation is the same, bit for bit, as without the cap.
pub(crate) fn separation_within(
    a: &Core,
    ra: f64,
    pa: &Pose,
    b: &Core,
    rb: f64,
    pb: &Pose,
    cap: f64,
) -> Option<Separation> {
    if let (Some(sa), Some(sb)) = (ends(a, pa), ends(b, pb)) {
        let (la, lb) = query::details::closest_points_segment_segment_with_locations_nD(
            (&sa.0, &sa.1),
            (&sb.0, &sb.1),
        );
        let seg_a = Segment::new(sa.0, sa.1);
        let seg_b = Segment::new(sb.0, sb.1);
        let (qa, qb) = (seg_a.point_at(&la), seg_b.point_at(&lb));
        return Some(rounded(qa, qb, (qb - qa).length(), ra, rb));
    }
    let (a_geom, posa) = parry_geom(a, pa);
    let (b_geom, posb) = parry_geom(b, pb);
    let (ga, gb) = (a_geom.shape(), b_geom.shape());
    let max_core = if cap.is_finite() {
        (cap + ra + rb).max(0.0)
    } else {
        f64::MAX
    };
    Some(
        match support_map_closest_points(&posa, ga, &posb, gb, max_core)
            .unwrap_or_else(|| query::closest_points(&posa, ga, &posb, gb, max_core))
        {
            Ok(ClosestPoints::WithinMargin(p, q)) => rounded(p, q, (q - p).length(), ra, rb),
            Ok(ClosestPoints::Disjoint) if max_core < f64::MAX => return None,
            _ => match query::contact(&posa, ga, &posb, gb, 0.0) {
                Ok(Some(c)) => Separation {
                    distance: c.dist.min(0.0) - ra - rb,
                    point_a: arr(c.point1 - c.normal1 * ra),
                    point_b: arr(c.point2 + c.normal1 * rb),
                },
                // Touching exactly (GJK reports an intersection, EPA no depth).
                _ => {
                    let p = pv(&pa.pos);
                    Separation {
                        distance: -ra - rb,
                        point_a: arr(p),
                        point_b: arr(p),
                    }
                }
            },
        },
    )
}

/// Parry's GJK closest points for two support maps (neither a ball nor both segments, which
/// parry's dispatcher answers in closed form), started from the direction of the second
/// shape's origin seen from the first's: the support points there are the nearest features
/// when the shapes are apart, so GJK converges in fewer iterations than from parry's default
/// start (the opposite direction). `None`: not such a pair (the dispatcher answers).
fn support_map_closest_points(
    pos1: &PPose,
    g1: &dyn Shape,
    pos2: &PPose,
    g2: &dyn Shape,
    max_dist: f64,
) -> Option<Result<ClosestPoints, parry3d_f64::query::Unsupported>> {
    if g1.as_ball().is_some()
        || g2.as_ball().is_some()
        || (g1.as_segment().is_some() && g2.as_segment().is_some())
    {
        return None;
    }
    let (s1, s2) = (g1.as_support_map()?, g2.as_support_map()?);
    let pos12 = pos1.inv_mul(pos2);
    let result = query::details::closest_points_support_map_support_map_with_params(
        &pos12,
        s1,
        s2,
        max_dist,
        &mut VoronoiSimplex::new(),
        Some(pos12.translation),
    );
    Some(Ok(match result {
        GJKResult::ClosestPoints(p1, p2, _) => {
            ClosestPoints::WithinMargin(pos1 * p1, pos2 * pos12.inverse_transform_point(p2))
        }
        GJKResult::NoIntersection(_) => ClosestPoints::Disjoint,
        GJKResult::Intersection | GJKResult::Proximity(_) => ClosestPoints::Intersecting,
    }))
}

/// The height above the plane `z = table_z` of the lowest of `points` (base frame), rounded by
/// `r`.
fn lowest(points: impl Iterator<Item = PVec>, r: f64, table_z: f64) -> Separation {
    let low = points
        .min_by(|a, b| a.z.total_cmp(&b.z))
        .unwrap_or(PVec::ZERO);
    Separation {
        distance: low.z - r - table_z,
        point_a: arr(PVec::new(low.x, low.y, low.z - r)),
        point_b: [low.x, low.y, table_z],
    }
}

/// Signed height of the lowest point of a placed body above the plane `z = table_z`, with that
/// point and its projection on the plane.
pub(crate) fn above_table(core: &Core, r: f64, p: &Pose, table_z: f64) -> Separation {
    let low = match ends(core, p) {
        Some((a, b)) => {
            if a.z <= b.z {
                a
            } else {
                b
            }
        }
        None => {
            let sm: &dyn SupportMap = match core {
                Core::Cuboid(c) => c,
                Core::Cylinder(c) => c,
                Core::Convex(c) => c.as_ref(),
                Core::TriMesh(m) => {
                    // The lowest vertex (a mesh is no support map; obstacles are never checked
                    // against the table, robot bodies are never meshes of this kind).
                    let q = to_parry(p);
                    return lowest(
                        m.vertices().iter().map(|v| q.transform_point(*v)),
                        r,
                        table_z,
                    );
                }
                Core::Compound(c) => {
                    // The lowest corner of the bounding box (obstacles are never checked
                    // against the table): a lower bound.
                    let b = c.local_aabb();
                    let q = to_parry(p);
                    let pick = |k: usize, bit: usize, lo: f64, hi: f64| {
                        if k >> bit & 1 == 1 { hi } else { lo }
                    };
                    let corners = (0..8).map(|k| {
                        q.transform_point(PVec::new(
                            pick(k, 0, b.mins.x, b.maxs.x),
                            pick(k, 1, b.mins.y, b.maxs.y),
                            pick(k, 2, b.mins.z, b.maxs.z),
                        ))
                    });
                    return lowest(corners, r, table_z);
                }
                Core::Point | Core::Segment { .. } => unreachable!("handled above"),
            };
            sm.support_point(&to_parry(p), -PVec::Z)
        }
    };
    let bottom = PVec::new(low.x, low.y, low.z - r);
    Separation {
        distance: bottom.z - table_z,
        point_a: arr(bottom),
        point_b: [bottom.x, bottom.y, table_z],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat3;
    use parry3d_f64::shape::{Cuboid, Cylinder};

    fn at(x: f64, y: f64, z: f64) -> Pose {
        Pose::from_translation(Vec3::new(x, y, z))
    }

    #[test]
    fn spheres_and_capsules_are_closed_form() {
        // Two spheres 1 m apart, radii 0.1 and 0.2.
        let s = separation(
            &Core::Point,
            0.1,
            &at(0., 0., 0.),
            &Core::Point,
            0.2,
            &at(1., 0., 0.),
        );
        assert_eq!(s.distance, 0.7);
        assert_eq!(s.point_a, [0.1, 0.0, 0.0]);
        // Two parallel capsules along z, 0.5 apart in x, offset in z: the overlap of the
        // segments gives 0.5 − r1 − r2.
        let seg = Core::Segment { half: 0.2 };
        let s = separation(&seg, 0.05, &at(0., 0., 0.), &seg, 0.05, &at(0.5, 0., 0.1));
        assert!((s.distance - 0.4).abs() < 1e-15);
        // Crossing capsules: −(r1 + r2).
        let rx = Pose::new(
            Mat3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
            Vec3::zeros(),
        );
        let s = separation(&seg, 0.05, &at(0., 0., 0.), &seg, 0.03, &rx);
        assert!((s.distance + 0.08).abs() < 1e-15);
        // Sphere against the end of a capsule: end point at z = 0.2.
        let s = separation(
            &seg,
            0.05,
            &at(0., 0., 0.),
            &Core::Point,
            0.1,
            &at(0., 0., 1.0),
        );
        assert!((s.distance - (0.8 - 0.15)).abs() < 1e-15);
    }

    /// GJK started from the direction between the shapes finds the distance that parry's
    /// dispatcher finds from its default start, on random poses of boxes, cylinders and a
    /// convex hull, rounded or not, apart and overlapping: between polytopes to rounding,
    /// with a cylinder to parry's GJK tolerance on a curved side (both starts stop within a
    /// few µm there, and neither is the closer in total); a capped query returns the uncapped
    /// separation bit for bit or certifies it beyond the cap.
    #[test]
    fn the_started_gjk_agrees_with_parrys_dispatcher() {
        use rand::{RngExt as _, SeedableRng as _};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let hull: Vec<PVec> = (0..40)
            .map(|_| {
                PVec::new(
                    rng.random_range(-0.1..0.1),
                    rng.random_range(-0.05..0.05),
                    rng.random_range(-0.15..0.15),
                )
            })
            .collect();
        let convex = parry3d_f64::shape::ConvexPolyhedron::from_convex_hull(&hull).unwrap();
        let cores = [
            Core::Cuboid(Cuboid::new(PVec::new(0.1, 0.05, 0.2))),
            Core::Cylinder(Cylinder::new(0.1, 0.04)),
            Core::Convex(std::sync::Arc::new(convex)),
        ];
        let (mut apart, mut capped, mut worst) = (0, 0, 0.0_f64);
        // Each start's excess over the better of the two (GJK's distances are upper bounds:
        // the witnesses lie on the shapes).
        let (mut excess_ours, mut excess_default) = (0.0, 0.0);
        let mut polytopes = 0.0_f64;
        for case in 0..900 {
            let (a, b) = (&cores[case % 3], &cores[(case / 3) % 3]);
            let mut pose = || {
                let r = nalgebra::Rotation3::from_euler_angles(
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-3.0..3.0),
                );
                let v = Vec3::new(
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.3),
                );
                Pose::new(*r.matrix(), v)
            };
            let (pa, pb) = (pose(), pose());
            let (ra, rb) = if case % 2 == 0 {
                (0.0, 0.0)
            } else {
                (0.01, 0.02)
            };
            let ours = separation(a, ra, &pa, b, rb, &pb);
            let reference = query::closest_points(
                &to_parry(&pa),
                a.shape().unwrap(),
                &to_parry(&pb),
                b.shape().unwrap(),
                f64::MAX,
            )
            .unwrap();
            if let ClosestPoints::WithinMargin(p, q) = reference {
                let d = (q - p).length();
                if d > 1e-9 {
                    apart += 1;
                    let o = ours.distance + ra + rb;
                    if case % 3 != 1 && (case / 3) % 3 != 1 {
                        // Polytopes: GJK converges to the exact distance from either start.
                        polytopes = polytopes.max((o - d).abs() / d);
                    } else {
                        // A cylinder's curved side: parry's GJK stops within a few µm.
                        worst = worst.max((o - d).abs());
                    }
                    excess_ours += o - o.min(d);
                    excess_default += d - o.min(d);
                }
            }
            let cap = rng.random_range(-0.05..0.3);
            match separation_within(a, ra, &pa, b, rb, &pb, cap) {
                Some(s) => assert_eq!(s, ours, "case {case}"),
                None => {
                    capped += 1;
                    assert!(
                        ours.distance > cap,
                        "case {case}: {} <= {cap}",
                        ours.distance
                    );
                }
            }
        }
        assert!(
            apart > 300 && capped > 100,
            "{apart} apart, {capped} capped"
        );
        assert!(
            polytopes < 1e-9,
            "relative difference {polytopes} between polytopes"
        );
        assert!(worst < 2e-5, "difference {worst} m with a cylinder");
        assert!(
            excess_ours <= 2.0 * excess_default,
            "{excess_ours} vs {excess_default}"
        );
    }

    #[test]
    fn boxes_cylinders_and_the_table() {
        let b = Core::Cuboid(Cuboid::new(PVec::new(0.1, 0.2, 0.3)));
        // Sphere 1 m above the box centre along z: 1 − 0.3 − r.
        let s = separation(
            &b,
            0.0,
            &at(0., 0., 0.),
            &Core::Point,
            0.1,
            &at(0., 0., 1.0),
        );
        assert!((s.distance - 0.6).abs() < 1e-12, "{s:?}");
        // Box against box, apart along x.
        let s = separation(&b, 0.0, &at(0., 0., 0.), &b, 0.0, &at(0.5, 0., 0.));
        assert!((s.distance - 0.3).abs() < 1e-12);
        // Overlapping boxes: depth 0.05 along x.
        let s = separation(&b, 0.0, &at(0., 0., 0.), &b, 0.0, &at(0.15, 0., 0.));
        assert!((s.distance + 0.05).abs() < 1e-9, "{s:?}");
        // A cylinder (parry y axis) lying on the table: lowest point at −radius.
        let c = Core::Cylinder(Cylinder::new(0.2, 0.05));
        let p = Pose::new(
            super::super::body::cylinder_core_rotation(),
            Vec3::new(0., 0., 1.0),
        );
        let t = above_table(&c, 0.0, &p, 0.5);
        assert!((t.distance - (1.0 - 0.2 - 0.5)).abs() < 1e-12, "{t:?}");
        let t = above_table(&Core::Segment { half: 0.2 }, 0.05, &at(0., 0., 1.0), 0.0);
        assert!((t.distance - 0.75).abs() < 1e-15);
        let t = above_table(&b, 0.0, &at(0., 0., 0.25), 0.0);
        assert!((t.distance + 0.05).abs() < 1e-15);
    }
}

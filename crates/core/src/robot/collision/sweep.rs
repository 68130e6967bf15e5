//! Swept (continuous) collision along the joint path between two waypoints, by conservative
//! advancement with a certified displacement bound (Schwarzer, Saha and Latombe, "Adaptive
//! dynamic collision checking for single and multiple articulated robots in complex
//! environments", IEEE T-RO 21(3), 2005).
//!
//! Over a sub-interval `[s0, s1]` of a segment, no point of a moving body travels farther than
//! `D = Σ_j e_j r_j` from where it was at `s0`, with `e_j = max |q_j(s) − q_j(s0)|` the joint's
//! largest excursion there (exact for the cubic path, [`JointSpline::excursion`]) and `r_j`
//! ([`SweepRadii`]) the largest distance from joint `j`'s axis to any point of the body (1 for
//! a prismatic joint; 0 for a joint the body does not move with). A pair whose clearance at `s0`
//! exceeds the sum of its two parties' bounds (a static party, the table or an obstacle: 0)
//! cannot touch on the sub-interval; otherwise it is halved, so a collision between two
//! waypoints cannot be missed, and no fixed sub-sampling is involved.

use super::check::{Closest, FrameRule, HeldObject, Motion as _, any_below_moving, closest, place};
use super::{CollisionSetup, GeometryData, GeometryModel};
use crate::math::spline::JointSpline;
use crate::robot::model::JointKind;
use crate::robot::{Data, Model};

/// Halvings of a segment at most (2⁻²⁰ of it; below, a pair whose clearance still cannot be
/// certified is within a fraction of a micrometre of its requirement and is reported).
pub const MAX_DEPTH: u32 = 20;

/// An interval is certified when every inflated clearance is at least this (m): positive, so
/// a bound that is exactly tight never certifies a touch.
const CERTIFY_EPS: f64 = 1e-12;

/// Per body and joint, the largest distance from the joint's axis to any point of the body
/// (and of the held object): `r_j` of the displacement bound, 0 for a joint the body does not
/// move with.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRadii {
    dof: usize,
    /// `r_{b,j}` per body (body-major; m per rad, 1 for a prismatic joint).
    body: Vec<f64>,
    /// The same, joint-major (`r_{b,j}` at `j · bodies + b`): every body's bound in one pass.
    body_by_joint: Vec<f64>,
    /// `r_j` of the held object.
    object: Vec<f64>,
    /// Per joint, the a-priori bound on how far its origin can move per radian of each
    /// earlier joint (`reach[j] − reach[i]`), row-major `dof × dof`.
    origin: Vec<f64>,
    /// Per body: its bounding radius, or `None` when it does not move.
    moving: Vec<Option<f64>>,
    /// The held object's bounding radius.
    object_radius: f64,
    /// Prismatic joints (their bound is the travel itself, never tightened).
    prismatic: Vec<bool>,
}

impl SweepRadii {
    /// The radii for `model`'s bodies and `object` (held at the TCP). Configuration-
    /// independent: the distance from joint `j`'s origin to joint `k`'s is at most the sum of
    /// the chain offsets between them (plus a prismatic joint's largest travel), and a body's
    /// points lie within its bounding sphere.
    pub fn new(model: &Model, geometry: &GeometryModel, object: Option<&HeldObject>) -> Self {
        let n = model.dof();
        // reach[k] = Σ_{0 < i ≤ k} offset_i: the chain length from joint 0's origin to joint k's.
        let mut reach = vec![0.0; n];
        let mut acc = 0.0;
        for (k, j) in model.joints.iter().enumerate() {
            if k > 0 {
                acc += j.prev_from_joint.pos.norm();
            }
            reach[k] = acc;
            if j.kind == JointKind::Prismatic {
                acc += j.lower.abs().max(j.upper.abs());
            }
        }
        let row = |k: Option<usize>, radius: f64| -> Vec<f64> {
            (0..n)
                .map(|j| match k {
                    Some(k) if j <= k => {
                        if model.joints[j].kind == JointKind::Prismatic {
                            1.0
                        } else {
                            reach[k] - reach[j] + radius
                        }
                    }
                    _ => 0.0,
                })
                .collect()
        };
        let mut body = Vec::with_capacity(geometry.bodies.len() * n);
        for b in &geometry.bodies {
            let c = b.joint_from_core.transform_point(&b.bound_center);
            body.extend(row(b.after_joint, c.norm() + b.bound_radius));
        }
        let object_row = match object {
            Some(o) if n > 0 => {
                let c = model.last_to_tcp.mul(&o.tcp_from_core).pos;
                row(Some(n - 1), c.norm() + o.bound_radius)
            }
            _ => vec![0.0; n],
        };
        let mut origin = vec![0.0; n * n];
        for j in 0..n {
            for i in 0..j {
                origin[j * n + i] = if model.joints[i].kind == JointKind::Prismatic {
                    1.0
                } else {
                    reach[j] - reach[i]
                };
            }
        }
        Self {
            dof: n,
            body_by_joint: {
                let nb = geometry.bodies.len();
                let mut t = vec![0.0; n * nb];
                for b in 0..nb {
                    for j in 0..n {
                        t[j * nb + b] = body[b * n + j];
                    }
                }
                t
            },
            body,
            object: object_row,
            origin,
            moving: geometry
                .bodies
                .iter()
                .map(|b| b.after_joint.map(|_| b.bound_radius))
                .collect(),
            object_radius: object.map_or(0.0, |o| o.bound_radius),
            prismatic: model
                .joints
                .iter()
                .map(|j| j.kind == JointKind::Prismatic)
                .collect(),
        }
    }

    /// Each moving party's displacement bound over an interval with joint excursions `e`,
    /// tightened by the configuration at its start (placed in `data`, `gdata`): the distance
    /// from a point to joint `j`'s axis during the interval is at most its distance to joint
    /// `j`'s origin at the start, plus how far the point and the origin can move at all (the
    /// configuration-independent bounds). Writes the bounds into `gdata`'s inflation: the tests'
    /// reference; the check itself asks for each party's bound lazily (`IntervalMotion`).
    #[cfg(test)]
    pub(crate) fn inflate(
        &self,
        data: &Data,
        gdata: &mut GeometryData,
        object_centre: Option<crate::math::Vec3>,
        e: &[f64],
    ) {
        let om = self.origin_motion(e);
        for b in 0..self.moving.len() {
            gdata.inflate[b] =
                self.party_bound(Some(b), data, &gdata.centers, object_centre, e, &om);
        }
        gdata.inflate_object = self.party_bound(None, data, &gdata.centers, object_centre, e, &om);
    }

    /// How far each joint's origin can move over an interval with joint excursions `e`
    /// (`None` for a chain longer than 16 joints: the loose bounds alone are used).
    fn origin_motion(&self, e: &[f64]) -> Option<[f64; 16]> {
        let n = self.dof;
        let mut om = [0.0_f64; 16];
        if n > om.len() {
            return None;
        }
        let e = &e[..n];
        // Row j of `origin` holds the earlier joints' terms in its first j entries.
        #[allow(clippy::needless_range_loop)]
        for j in 1..n {
            let row = &self.origin[j * n..j * n + j];
            let mut sum = 0.0;
            for (r, e) in row.iter().zip(e) {
                sum += r * e;
            }
            om[j] = sum;
        }
        Some(om)
    }

    /// The tightened displacement bound of body `b` (`None`: the held object, centred at
    /// `object_centre`) over an interval with joint excursions `e`, from the configuration
    /// placed in `data` (`centers`: the bodies' bounding-sphere centres) and the origins'
    /// motion `om` ([`Self::origin_motion`]).
    fn party_bound(
        &self,
        b: Option<usize>,
        data: &Data,
        centers: &[crate::math::Vec3],
        object_centre: Option<crate::math::Vec3>,
        e: &[f64],
        om: &Option<[f64; 16]>,
    ) -> f64 {
        let n = self.dof;
        let (row, c, radius) = match b {
            Some(b) => match self.moving[b] {
                Some(radius) => (&self.body[b * n..(b + 1) * n], centers[b], radius),
                None => return 0.0,
            },
            None => match object_centre {
                Some(c) => (&self.object[..], c, self.object_radius),
                None => return 0.0,
            },
        };
        let loose: f64 = row.iter().zip(e).map(|(r, e)| r * e).sum();
        let Some(om) = om else {
            return loose;
        };
        let mut tight = 0.0;
        let joints = row
            .iter()
            .zip(e)
            .zip(&self.prismatic)
            .zip(&data.frames[..n]);
        for ((((&r, &e), &prismatic), frame), &o) in joints.zip(om.iter()) {
            if e == 0.0 || r == 0.0 {
                continue;
            }
            if prismatic {
                tight += e * r;
                continue;
            }
            let near = (c - frame.pos).norm() + radius + loose + o;
            tight += e * r.min(near);
        }
        tight.min(loose)
    }

    /// Every body's displacement bound given the joints' excursions `e` into `out` (one per
    /// body): [`Self::body_bound`] for all of them at once, summed in the same order, so the
    /// same bits.
    pub fn body_bounds(&self, e: &[f64], out: &mut [f64]) {
        body_bounds_by_joint(&self.body_by_joint, e, out);
    }

    /// The displacement bound of body `b` given the joints' excursions `e`.
    #[inline]
    pub fn body_bound(&self, b: usize, e: &[f64]) -> f64 {
        let r = &self.body[b * self.dof..(b + 1) * self.dof];
        r.iter().zip(e).map(|(r, e)| r * e).sum()
    }

    /// The displacement bound of the held object given the joints' excursions `e`.
    #[inline]
    pub fn object_bound(&self, e: &[f64]) -> f64 {
        self.object.iter().zip(e).map(|(r, e)| r * e).sum()
    }
}

/// The parties' bounds over one interval, tight ones computed when a pair needs them
/// ([`super::check::any_below_moving`]): the same values [`SweepRadii::inflate`] writes.
struct IntervalMotion<'a> {
    radii: &'a SweepRadii,
    e: &'a [f64],
    object_centre: Option<crate::math::Vec3>,
    /// Per body, then the held object: the loose bound.
    loose: &'a [f64],
    /// The same for the tight bound, NaN until computed.
    tight: &'a mut [f64],
    /// The origins' motion, once a tight bound is asked for (`om_known`).
    om: Option<[f64; 16]>,
    om_known: bool,
}

impl<'a> IntervalMotion<'a> {
    /// The bounds over the interval whose excursions and loose bounds `scratch` holds
    /// ([`loose_bounds`]), with the tight bounds already in it (NaN: not computed yet).
    fn new(
        radii: &'a SweepRadii,
        scratch: &'a mut SweepScratch,
        object_centre: Option<crate::math::Vec3>,
    ) -> Self {
        Self {
            radii,
            e: &scratch.e,
            object_centre,
            loose: &scratch.loose,
            tight: &mut scratch.tight,
            om: None,
            om_known: false,
        }
    }
}

impl super::check::Motion for IntervalMotion<'_> {
    #[inline]
    fn loose(&self, b: Option<usize>) -> f64 {
        self.loose[b.unwrap_or(self.loose.len() - 1)]
    }

    fn tight(&mut self, b: Option<usize>, data: &Data, centers: &[crate::math::Vec3]) -> f64 {
        let k = b.unwrap_or(self.tight.len() - 1);
        if self.tight[k].is_nan() {
            if !self.om_known {
                self.om = self.radii.origin_motion(self.e);
                self.om_known = true;
            }
            self.tight[k] =
                self.radii
                    .party_bound(b, data, centers, self.object_centre, self.e, &self.om);
        }
        self.tight[k]
    }
}

/// [`SweepRadii::body_bounds`] over its joint-major radii, compiled for the baseline and for
/// AVX and chosen at run time (each body's sum in the same order either way, so the same
/// bits).
#[multiversion::multiversion(targets("x86_64+avx"))]
fn body_bounds_by_joint(by_joint: &[f64], e: &[f64], out: &mut [f64]) {
    let nb = out.len();
    out.iter_mut().for_each(|x| *x = 0.0);
    if nb == 0 {
        return;
    }
    for (col, e) in by_joint.chunks_exact(nb).zip(e) {
        for (x, r) in out.iter_mut().zip(col) {
            *x += r * e;
        }
    }
}

/// No motion: the plain clearances (a contact check through the same decision query).
struct Still;

impl super::check::Motion for Still {
    #[inline]
    fn loose(&self, _: Option<usize>) -> f64 {
        0.0
    }

    #[inline]
    fn tight(&mut self, _: Option<usize>, _: &Data, _: &[crate::math::Vec3]) -> f64 {
        0.0
    }
}

/// Each party's loose bound for the excursions in `scratch` into its buffer (per body, then
/// the held object; every one infinite when one is not a number), and the largest.
fn loose_bounds(radii: &SweepRadii, bodies: usize, scratch: &mut SweepScratch) -> f64 {
    scratch.loose.resize(bodies + 1, 0.0);
    scratch.tight.resize(bodies + 1, 0.0);
    let object = radii.object_bound(&scratch.e);
    scratch.loose[bodies] = object;
    radii.body_bounds(&scratch.e, &mut scratch.loose[..bodies]);
    let mut worst = object;
    for l in &scratch.loose[..bodies] {
        worst = worst.max(*l);
    }
    if !scratch.loose.iter().all(|l| *l >= 0.0) {
        // The loose bounds must not be below the tight ones.
        scratch.loose.iter_mut().for_each(|l| *l = f64::INFINITY);
    }
    worst
}

/// Whether some pair's inflated clearance is below [`CERTIFY_EPS`] over the interval whose
/// excursions and loose bounds `scratch` holds ([`loose_bounds`]), from the configuration
/// placed in `data` and `gdata`: [`any_below`] with every party's requirement grown by its
/// tight bound ([`SweepRadii::inflate`]), each computed only where a pair needs it.
#[allow(clippy::too_many_arguments)]
fn interval_violated(
    geometry: &GeometryModel,
    setup: &CollisionSetup,
    object: Option<&HeldObject>,
    rule: &FrameRule,
    radii: &SweepRadii,
    data: &Data,
    gdata: &mut GeometryData,
    scratch: &mut SweepScratch,
) -> bool {
    let object_centre = object.map(|o| data.tcp.mul(&o.tcp_from_core).pos);
    scratch.tight.iter_mut().for_each(|t| *t = f64::NAN);
    let mut motion = IntervalMotion::new(radii, scratch, object_centre);
    any_below_moving(
        geometry,
        setup,
        object,
        rule,
        data,
        gdata,
        CERTIFY_EPS,
        &mut motion,
    )
}

/// What a swept check of one segment found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweptContact {
    /// Seconds into the segment of the first configuration found in contact (or, when none
    /// penetrates, of a touch whose clearance could not be certified at [`MAX_DEPTH`]).
    pub s: f64,
    /// The pair there.
    pub closest: Closest,
}

/// Scratch of the swept check: the configuration, excursion and bound buffers (no allocation
/// per segment).
#[derive(Clone, Debug)]
pub struct SweepScratch {
    q: Vec<f64>,
    e: Vec<f64>,
    /// Per body, then the held object: the loose and the tight bound of an interval (sized
    /// at the first segment).
    loose: Vec<f64>,
    tight: Vec<f64>,
}

impl SweepScratch {
    /// Scratch for `model`.
    pub fn new(model: &Model) -> Self {
        Self {
            q: vec![0.0; model.dof()],
            e: vec![0.0; model.dof()],
            loose: Vec::new(),
            tight: Vec::new(),
        }
    }
}

/// What the caller already knows about a segment's first waypoint: its configuration, which
/// `data` and `gdata` hold placed, and the smallest clearance there under the segment's rule
/// (the waypoint check's).
#[derive(Clone, Copy, Debug)]
pub struct SegmentStart<'a> {
    /// The configuration placed in `data` and `gdata`.
    pub q: &'a [f64],
    /// Its smallest clearance.
    pub clearance: f64,
}

/// Checks segment `seg` of `path` under `rule` by conservative advancement, depth first, so
/// the contact returned is the earliest found. With `start` (the waypoint check's placement and
/// clearance), a segment is certified without a query when no pair's parties can move together
/// by as much as that clearance: first by the loose radius bound, then by the per-body bounds
/// at the placed configuration, pair by pair; and the first configuration is not placed again.
/// Returns the contact (or `None`: the whole segment keeps every clearance) and the number of
/// configurations evaluated. Leaves `data` and `gdata` at the last configuration evaluated.
#[allow(clippy::too_many_arguments)]
pub fn sweep_segment(
    model: &Model,
    geometry: &GeometryModel,
    setup: &CollisionSetup,
    object: Option<&HeldObject>,
    rule: &FrameRule,
    radii: &SweepRadii,
    path: &JointSpline,
    seg: usize,
    data: &mut Data,
    gdata: &mut GeometryData,
    scratch: &mut SweepScratch,
    start: Option<SegmentStart<'_>>,
) -> (Option<SweptContact>, u32) {
    let h = path.duration(seg);
    // Whether `data`/`gdata` hold the placement of the segment's first configuration.
    let mut placed_start = false;
    // The whole segment at once from the clearance already known at its first waypoint: no
    // pair can close by more than twice the largest motion bound of any party.
    if let Some(st) = start {
        let c = st.clearance;
        for (j, e) in scratch.e.iter_mut().enumerate() {
            *e = path.excursion(seg, j, 0.0, h);
        }
        let worst = loose_bounds(radii, gdata.inflate.len(), scratch);
        if c > 2.0 * worst {
            return (None, 1);
        }
        // The spline starts exactly at its knot (no continuous joint unwrapped there): the
        // caller's placement is the first configuration's.
        path.position(seg, 0.0, &mut scratch.q);
        if scratch.q == st.q {
            placed_start = true;
            // Pair by pair with the tight per-body bounds at the placed configuration, reusing
            // the waypoint check's exact queries.
            if !interval_violated(geometry, setup, object, rule, radii, data, gdata, scratch) {
                return (None, 1);
            }
            // Or every pair's clearance is at least `c`, so it keeps its inflated requirement
            // when `c` exceeds the largest sum of its two parties' bounds (every tight bound,
            // those the decision computed kept).
            let bodies = gdata.inflate.len();
            let centre = object.map(|o| data.tcp.mul(&o.tcp_from_core).pos);
            let mut motion = IntervalMotion::new(radii, scratch, centre);
            for b in 0..bodies {
                motion.tight(Some(b), data, &gdata.centers);
            }
            let object_bound = object.map(|_| motion.tight(None, data, &gdata.centers));
            let t = setup.largest_inflation(
                &scratch.tight[..bodies],
                object_bound,
                rule.object_table.is_some(),
            );
            if c - t >= CERTIFY_EPS {
                return (None, 1);
            }
            // Not certified: the loop's first interval is this whole segment at this
            // placement, known to violate.
        }
    }
    // Depth-first stack of (s0, s1, depth): at most MAX_DEPTH + 1 entries.
    let mut stack = [(0.0_f64, 0.0_f64, 0_u32); MAX_DEPTH as usize + 2];
    stack[0] = (0.0, h, 0);
    let mut top = 1;
    let mut evaluated = 0;
    let mut tentative = None;
    // The `s` whose configuration `data`/`gdata` hold placed: an earlier half starts where its
    // interval did and is popped right after it, so it is not placed again.
    let mut placed_at = placed_start.then_some(0.0);
    // The `s` whose configuration is known to touch nothing: the caller's first waypoint keeps
    // every clearance (`start.clearance ≥ 0`, under the same rule), and a contact check that
    // found nothing holds for the later intervals from the same `s`.
    let mut free_at = start
        .filter(|st| placed_start && st.clearance >= 0.0)
        .map(|_| 0.0);
    while top > 0 {
        top -= 1;
        let (s0, s1, depth) = stack[top];
        // Certify [s0, s1] first: every pair keeps its requirement plus how far its parties
        // can move there (a static party: 0). Only an interval that is not certified needs the
        // plain distances at s0. The whole segment from the caller's placement was decided
        // above.
        evaluated += 1;
        if !(placed_start && s0 == 0.0 && depth == 0) {
            if placed_at != Some(s0) {
                path.position(seg, s0, &mut scratch.q);
                place(model, geometry, data, gdata, &scratch.q);
                placed_at = Some(s0);
            }
            for (j, e) in scratch.e.iter_mut().enumerate() {
                *e = path.excursion(seg, j, s0, s1);
            }
            loose_bounds(radii, gdata.inflate.len(), scratch);
            // A decision query: is any inflated clearance not positive?
            if !interval_violated(geometry, setup, object, rule, radii, data, gdata, scratch) {
                continue;
            }
        }
        // A contact at s0 (another decision query, reusing the exact queries just made
        // there), reported by its closest pair.
        if free_at == Some(s0)
            || !any_below_moving(geometry, setup, object, rule, data, gdata, 0.0, &mut Still)
        {
            free_at = Some(s0);
        } else if let Some(w) = closest(geometry, setup, object, rule, data, gdata) {
            return (Some(SweptContact { s: s0, closest: w }), evaluated);
        }
        if depth >= MAX_DEPTH {
            // Within a fraction of a micrometre of touching (the time of first contact, as
            // conservative advancement converges to it): go on past it, where a penetration
            // is found; a graze that never penetrates is reported as this touch.
            if tentative.is_none() {
                tentative = closest(geometry, setup, object, rule, data, gdata)
                    .map(|w| SweptContact { s: s0, closest: w });
            }
            continue;
        }
        let mid = 0.5 * (s0 + s1);
        // The later half first onto the stack, so the earlier one is checked first.
        stack[top] = (mid, s1, depth + 1);
        stack[top + 1] = (s0, mid, depth + 1);
        top += 2;
    }
    (tentative, evaluated)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Pose, Vec3};
    use crate::robot::collision::{Geometry, MeshSearch, Obstacle, closest};

    /// A shipped robot's model and geometry, from its URDF text (not through `robot::shipped`,
    /// which depends on this module).
    fn robot(urdf: &str, name: &str, tip: &str) -> (Model, GeometryModel) {
        let opts = crate::robot::ModelOptions {
            tip: Some(tip.into()),
            ..Default::default()
        };
        let model = crate::robot::model_from_urdf_str(urdf, name, &opts).unwrap();
        let geometry = GeometryModel::from_urdf_str(urdf, &model, &MeshSearch::default()).unwrap();
        (model, geometry)
    }

    /// Both waypoints are clear, the joint path between them passes through a 1 cm board: the
    /// swept check finds the contact inside the interval a dense sampling finds, and with the
    /// board gone finds nothing.
    #[test]
    fn a_board_between_two_clear_waypoints_is_found() {
        let (model, geometry) = robot(
            include_str!("../../../../../assets/robots/rm75.urdf"),
            "rm75",
            "link_7",
        );
        let mut data = Data::new(&model);
        let mut gdata = GeometryData::new(&geometry);
        let mid = vec![0.0, 0.6, 0.0, 1.2, 0.0, 0.8, 0.0];
        crate::robot::fk(&model, &mut data, &mid);
        let tcp = data.tcp.pos;
        assert!(tcp.x > 0.25, "the arm reaches out along x: {tcp:?}");
        let board = Obstacle::new(
            "board",
            Geometry::Box {
                size: [0.12, 0.01, 0.12],
            },
            Pose::new(crate::math::Mat3::identity(), Vec3::new(tcp.x, 0.0, tcp.z)),
            None,
        )
        .unwrap();
        let checked = geometry.allowed_collisions().checked_links().to_vec();
        let empty = CollisionSetup::new(&model, &geometry, &checked, -10.0, 0.0, 0.0);
        let setup = empty.clone().with_obstacles(vec![board], 0.0);
        let rule = FrameRule {
            tool_table: 0.0,
            object_table: None,
            object_region: 0.0,
        };
        let (mut a, mut b) = (mid.clone(), mid.clone());
        a[0] = -0.6;
        b[0] = 0.6;
        let path = JointSpline::new(&[0.0, 1.0], &[a.clone(), b.clone()]).unwrap();
        for q in [&a, &b] {
            place(&model, &geometry, &mut data, &mut gdata, q);
            let c = closest(&geometry, &setup, None, &rule, &data, &mut gdata).unwrap();
            assert!(c.clearance() > 0.02, "waypoint in contact: {c:?}");
        }
        // Dense reference: the interval in contact.
        let mut q = vec![0.0; 7];
        let (mut first, mut last) = (None, None);
        let n = 4000;
        for k in 0..=n {
            let s = k as f64 / n as f64;
            path.position(0, s, &mut q);
            place(&model, &geometry, &mut data, &mut gdata, &q);
            let c = closest(&geometry, &setup, None, &rule, &data, &mut gdata).unwrap();
            if c.clearance() < 0.0 {
                first.get_or_insert(s);
                last = Some(s);
            }
        }
        let (first, last) = (first.expect("the path crosses the board"), last.unwrap());
        let radii = SweepRadii::new(&model, &geometry, None);
        let mut scratch = SweepScratch::new(&model);
        let run = |setup: &CollisionSetup,
                   data: &mut Data,
                   gdata: &mut GeometryData,
                   scratch: &mut SweepScratch| {
            sweep_segment(
                &model, &geometry, setup, None, &rule, &radii, &path, 0, data, gdata, scratch, None,
            )
        };
        let (hit, evaluated) = run(&setup, &mut data, &mut gdata, &mut scratch);
        let hit = hit.expect("the swept check finds the board");
        assert!(
            hit.s >= first - 1.0 / n as f64 && hit.s <= last,
            "contact at {} outside [{first}, {last}]",
            hit.s
        );
        assert!(hit.closest.clearance() < 0.0, "{:?}", hit.closest);
        assert_eq!(hit.closest.b, super::super::Party::Obstacle(0));
        assert!(evaluated > 2 && evaluated < 2000, "{evaluated} evaluations");
        let (none, _) = run(&empty, &mut data, &mut gdata, &mut scratch);
        assert!(none.is_none(), "{none:?}");
    }

    /// What the swept check certifies is clear is clear: random segments around a board and the
    /// table, each certified one sampled densely without a contact, each contact found real.
    #[test]
    fn certified_segments_have_no_contact_between_their_waypoints() {
        use rand::{RngExt as _, SeedableRng as _};
        let (model, geometry) = robot(
            include_str!("../../../../../assets/robots/rm75.urdf"),
            "rm75",
            "link_7",
        );
        let board = Obstacle::new(
            "board",
            Geometry::Box {
                size: [0.3, 0.01, 0.3],
            },
            Pose::new(crate::math::Mat3::identity(), Vec3::new(0.4, 0.0, 0.3)),
            None,
        )
        .unwrap();
        let checked = geometry.allowed_collisions().checked_links().to_vec();
        let setup = CollisionSetup::new(&model, &geometry, &checked, 0.0, 0.005, 0.01)
            .with_obstacles(vec![board], 0.01);
        let rule = FrameRule {
            tool_table: 0.01,
            object_table: None,
            object_region: 0.01,
        };
        let radii = SweepRadii::new(&model, &geometry, None);
        let mut scratch = SweepScratch::new(&model);
        let (mut data, mut gdata) = (Data::new(&model), GeometryData::new(&geometry));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mid = [0.0, 0.6, 0.0, 1.2, 0.0, 0.8, 0.0];
        let (mut certified, mut found) = (0, 0);
        for _ in 0..150 {
            let w: Vec<Vec<f64>> = (0..2)
                .map(|_| {
                    mid.iter()
                        .map(|m| m + rng.random_range(-0.7..0.7))
                        .collect()
                })
                .collect();
            let path = JointSpline::new(&[0.0, 1.0], &w).unwrap();
            let mut q = vec![0.0; 7];
            place(&model, &geometry, &mut data, &mut gdata, &w[0]);
            let Some(c0) = closest(&geometry, &setup, None, &rule, &data, &mut gdata) else {
                continue;
            };
            if c0.clearance() < 0.0 {
                continue;
            }
            let (hit, _) = sweep_segment(
                &model,
                &geometry,
                &setup,
                None,
                &rule,
                &radii,
                &path,
                0,
                &mut data,
                &mut gdata,
                &mut scratch,
                Some(SegmentStart {
                    q: &w[0],
                    clearance: c0.clearance(),
                }),
            );
            match hit {
                None => {
                    certified += 1;
                    for k in 0..=400 {
                        path.position(0, k as f64 / 400.0, &mut q);
                        place(&model, &geometry, &mut data, &mut gdata, &q);
                        let c = closest(&geometry, &setup, None, &rule, &data, &mut gdata).unwrap();
                        assert!(c.clearance() >= -1e-9, "certified but {c:?} at {k}/400");
                    }
                }
                Some(h) => {
                    found += 1;
                    assert!(h.closest.clearance() < 1e-6, "{h:?}");
                }
            }
        }
        assert!(
            certified > 10 && found > 10,
            "{certified} certified, {found} found"
        );
    }

    /// The lazy bounds are the ones `inflate` writes, bit for bit, the loose ones never below
    /// them, and all bodies' loose bounds at once are each body's own.
    #[test]
    fn the_lazy_bounds_are_the_inflated_ones() {
        use crate::robot::collision::check::Motion as _;
        use rand::{RngExt as _, SeedableRng as _};
        let (model, geometry) = robot(
            include_str!("../../../../../assets/robots/rm75.urdf"),
            "rm75",
            "link_7",
        );
        let held = HeldObject::cuboid([0.05, 0.05, 0.1], Pose::IDENTITY);
        let radii = SweepRadii::new(&model, &geometry, Some(&held));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let mut data = Data::new(&model);
        let mut gdata = GeometryData::new(&geometry);
        let mut scratch = SweepScratch::new(&model);
        let n = geometry.bodies.len();
        for _ in 0..200 {
            let mut q = vec![0.0; model.dof()];
            model.random_configuration(&mut rng, &mut q);
            place(&model, &geometry, &mut data, &mut gdata, &q);
            for e in &mut scratch.e {
                *e = rng.random_range(0.0..0.2);
            }
            loose_bounds(&radii, n, &mut scratch);
            for b in 0..n {
                assert_eq!(
                    scratch.loose[b].to_bits(),
                    radii.body_bound(b, &scratch.e).to_bits()
                );
            }
            let centre = Some(data.tcp.mul(&held.tcp_from_core).pos);
            radii.inflate(&data, &mut gdata, centre, &scratch.e);
            let (inflate, inflate_object) = (gdata.inflate.clone(), gdata.inflate_object);
            gdata.clear_inflation();
            scratch.tight.iter_mut().for_each(|t| *t = f64::NAN);
            let mut motion = IntervalMotion::new(&radii, &mut scratch, centre);
            for b in (0..n).rev() {
                let t = motion.tight(Some(b), &data, &gdata.centers);
                assert_eq!(t.to_bits(), inflate[b].to_bits(), "body {b}");
                assert!(motion.loose(Some(b)) >= t);
            }
            let t = motion.tight(None, &data, &gdata.centers);
            assert_eq!(t.to_bits(), inflate_object.to_bits());
            assert!(motion.loose(None) >= t);
        }
    }

    /// The bound is certified: no point of a body moves farther than its bound over a random
    /// sub-interval (points of each body's bounding sphere, sampled densely).
    #[test]
    fn the_displacement_bound_holds() {
        use rand::{RngExt as _, SeedableRng as _};
        let (model, geometry) = robot(
            include_str!("../../../../../assets/robots/panda.urdf"),
            "panda",
            "panda_hand",
        );
        let radii = SweepRadii::new(&model, &geometry, None);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut data = Data::new(&model);
        let (mut g0, mut g1) = (GeometryData::new(&geometry), GeometryData::new(&geometry));
        for _ in 0..20 {
            let w: Vec<Vec<f64>> = (0..4)
                .map(|_| {
                    let mut q = vec![0.0; model.dof()];
                    model.random_configuration(&mut rng, &mut q);
                    q
                })
                .collect();
            let path = JointSpline::new(&[0.0, 0.3, 0.5, 1.0], &w).unwrap();
            let seg = rng.random_range(0..3);
            let h = path.duration(seg);
            let s0 = rng.random_range(0.0..h);
            let s1 = rng.random_range(s0..=h);
            let e: Vec<f64> = (0..model.dof())
                .map(|j| path.excursion(seg, j, s0, s1))
                .collect();
            let mut q = vec![0.0; model.dof()];
            path.position(seg, s0, &mut q);
            place(&model, &geometry, &mut data, &mut g0, &q);
            // The bound tightened by the start configuration holds too, and is no looser.
            radii.inflate(&data, &mut g0, None, &e);
            let tight = g0.inflate.clone();
            for (i, t) in tight.iter().enumerate() {
                assert!(*t <= radii.body_bound(i, &e) + 1e-12);
            }
            for k in 0..=200 {
                path.position(seg, s0 + (s1 - s0) * k as f64 / 200.0, &mut q);
                place(&model, &geometry, &mut data, &mut g1, &q);
                for (i, b) in geometry.bodies.iter().enumerate() {
                    let d = radii.body_bound(i, &e);
                    // The bounding sphere's centre and its 6 extreme points along the axes.
                    for dir in [
                        Vec3::zeros(),
                        Vec3::x(),
                        -Vec3::x(),
                        Vec3::y(),
                        -Vec3::y(),
                        Vec3::z(),
                        -Vec3::z(),
                    ] {
                        let p = dir * b.bound_radius + b.bound_center;
                        let moved = (g1.cores[i].transform_point(&p)
                            - g0.cores[i].transform_point(&p))
                        .norm();
                        assert!(moved <= d + 1e-9, "body {i} moved {moved} > bound {d}");
                        assert!(
                            moved <= tight[i] + 1e-9,
                            "body {i} moved {moved} > tightened bound {}",
                            tight[i]
                        );
                    }
                }
            }
        }
    }
}

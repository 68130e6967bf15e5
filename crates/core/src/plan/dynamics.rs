//! The `dynamics` stage (README "Dynamics and timing"): at the trajectory's own time stamps,
//! each joint's velocity, acceleration, jerk and torque against the robot's limits times the
//! `dynamics.*` factors.
//!
//! **Derivatives.** On the actual (possibly uneven) time stamps `t_k`, with `h_k = t_{k+1} −
//! t_k`, the arm at rest at the first and last frames (wrapped differences for continuous
//! joints):
//! - velocity: `v_0 = v_{N−1} = 0`; `v_k = (q_{k+1} − q_{k−1}) / (h_{k−1} + h_k)`;
//! - acceleration: the compact central second difference `a_k = 2 [(q_{k+1} − q_k)/h_k − (q_k −
//!   q_{k−1})/h_{k−1}] / (h_{k−1} + h_k)` (exact for a parabola on any spacing), and at the ends
//!   the constant acceleration that starts from rest (ends at rest) there, `a_0 = 2 (q_1 −
//!   q_0)/h_0²`, `a_{N−1} = 2 (q_{N−2} − q_{N−1})/h_{N−2}²`;
//! - jerk: the central difference of the accelerations `j_k = (a_{k+1} − a_{k−1}) / (h_{k−1} +
//!   h_k)`, one-sided at the ends;
//! - torque: RNEA (`crate::robot::dynamics::rnea`) at `(q_k, v_k, a_k)` with the held object
//!   as a payload at the TCP (it is held for the whole trajectory, which is the object's
//!   motion).
//!
//! **Limits.** Velocity from the URDF, acceleration and jerk from the robot's limits file,
//! effort from the limits file else the URDF, each overridable per joint by
//! `dynamics.limits`. A quantity with no limit on any joint is skipped, and the trace says
//! so ([`DynamicsInfo::skipped`]). Each quantity's peak is the largest `|x| / limit` over
//! joints and frames ([`DynamicsPeak`]), which no factor changes: [`classify`] compares it
//! with the factor, for the gate and for re-classification alike.

use serde::{Deserialize, Serialize};

pub use super::candidate::{DynamicsPeak, DynamicsTrace};
use super::candidate::{StageDetail, StageResult};
use super::settings::{DynamicsSettings, Settings, TimingSettings};
use super::stage::{Quantity, StageId};
use crate::math::Pose;
use crate::math::series::FrameSeries;
use crate::robot::dynamics::{Payload, last_body, rnea_with_last};
use crate::robot::{Data, JointKind, Model};
use crate::scene::Scene;
use crate::scene::Shape;

/// [`super::retime::retime`] or [`super::retime::topp_ra`]: a time law along a joint path.
type Law<T> = for<'l> fn(
    &Model,
    &mut Data,
    &crate::math::spline::JointSpline,
    &super::retime::Limits<'l>,
    Option<&Payload>,
    bool,
    usize,
    bool,
    bool,
) -> Result<T, super::retime::RetimeError>;

/// One quantity's limits, per joint (`None`: not checked for that joint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuantityLimits {
    /// Which quantity.
    pub quantity: Quantity,
    /// The robot's limit per joint (chain order), before the factor.
    pub limits: Vec<Option<f64>>,
    /// The factor (`dynamics.<quantity>`).
    pub factor: f64,
    /// Where the limits come from (`URDF`, the limits file's source, `settings`).
    pub source: String,
}

/// What the `dynamics` stage checks, the same for every candidate (the trace's `dynamics`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicsInfo {
    /// Joint names (chain order).
    pub joints: Vec<String>,
    /// Per quantity, in [`Quantity::ALL`]'s order.
    pub quantities: Vec<QuantityLimits>,
    /// The quantities not checked, each with why (`jerk: the robot's limits give none`).
    pub skipped: Vec<String>,
    /// The held object's mass (kg), when there is one.
    pub payload_kg: Option<f64>,
    /// Where the payload comes from (`object.mass_kg`, density × volume, or none).
    pub payload: String,
}

impl DynamicsInfo {
    /// The limits of `q`.
    pub fn limits(&self, q: Quantity) -> Option<&QuantityLimits> {
        self.quantities.iter().find(|l| l.quantity == q)
    }
}

/// The stage's shared inputs, built once per run.
#[derive(Clone, Debug)]
pub struct DynamicsContext {
    /// What is checked (copied into the trace).
    pub info: DynamicsInfo,
    /// The held object in its own frame (centre of mass at the origin).
    object: Option<Payload>,
    /// Whether the robot has inertial data (else torques are not computed).
    has_inertia: bool,
}

/// The held object's mass properties in its frame, and where the mass comes from.
fn object_payload(scene: &Scene, s: &DynamicsSettings) -> (Option<Payload>, String) {
    let Some(o) = &scene.file.object else {
        return (
            None,
            "none: the scene gives no object geometry (`object`)".into(),
        );
    };
    let [x, y, z] = o.size_m;
    let (volume, shape) = match o.shape {
        Shape::Box => (x * y * z, "box"),
        Shape::Cylinder => (std::f64::consts::PI * x * y / 4.0 * z, "cylinder"),
    };
    let (mass, why) = match o.mass_kg {
        Some(m) => (m, format!("object.mass_kg = {m} kg")),
        None => {
            let m = s.object_density_kg_m3 * volume;
            (
                m,
                format!(
                    "dynamics.object_density_kg_m3 {} × the {shape}'s volume {volume:.3e} m³ = {m:.4} kg",
                    s.object_density_kg_m3
                ),
            )
        }
    };
    if mass <= 0.0 {
        return (None, format!("none: {why}"));
    }
    // A uniform solid of the shape (cylinder axis along z, diameters x and y).
    let inertia = match o.shape {
        Shape::Box => crate::math::Mat3::from_diagonal(&crate::math::Vec3::new(
            mass * (y * y + z * z) / 12.0,
            mass * (x * x + z * z) / 12.0,
            mass * (x * x + y * y) / 12.0,
        )),
        Shape::Cylinder => {
            let r2 = (x * y) / 4.0;
            let side = mass * (3.0 * r2 + z * z) / 12.0;
            crate::math::Mat3::from_diagonal(&crate::math::Vec3::new(side, side, mass * r2 / 2.0))
        }
    };
    (
        Some(Payload {
            mass,
            com: crate::math::Vec3::zeros(),
            inertia,
        }),
        why,
    )
}

impl DynamicsContext {
    /// [`Self::new`] when `settings.dynamics.enabled`, else `None`.
    pub fn for_settings(
        model: &Model,
        settings: &Settings,
        scene: &Scene,
        src: &str,
    ) -> crate::Result<Option<Self>> {
        if settings.dynamics.enabled {
            Self::new(model, settings, scene, src).map(Some)
        } else {
            Ok(None)
        }
    }

    /// The stage's limits for `model` under `settings` (overrides by joint name; a name the
    /// robot does not have is an error naming `src` and the key), and the scene's payload.
    pub fn new(
        model: &Model,
        settings: &Settings,
        scene: &Scene,
        src: &str,
    ) -> crate::Result<Self> {
        let s = &settings.dynamics;
        let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
        for (q, map) in s.limits.iter() {
            if let Some(bad) = map.keys().find(|k| !names.contains(k)) {
                return Err(crate::Error::invalid(
                    src,
                    format!("dynamics.limits.{q}.{bad}"),
                    format!(
                        "robot \"{}\" has no joint \"{bad}\" (its joints: {})",
                        model.name,
                        names.join(", ")
                    ),
                ));
            }
        }
        let file = model.limits_source.as_deref();
        let has_inertia = model.inertias.iter().any(|b| b.mass > 0.0);
        let mut quantities = Vec::new();
        let mut skipped = Vec::new();
        for q in Quantity::ALL {
            let (over, factor) = match q {
                Quantity::Velocity => (&s.limits.velocity, s.velocity),
                Quantity::Acceleration => (&s.limits.acceleration, s.acceleration),
                Quantity::Jerk => (&s.limits.jerk, s.jerk),
                Quantity::Effort => (&s.limits.effort, s.effort),
            };
            let robot: Vec<Option<f64>> = model
                .joints
                .iter()
                .zip(&model.dynamic_limits)
                .map(|(j, d)| match q {
                    Quantity::Velocity => {
                        (j.velocity.is_finite() && j.velocity > 0.0).then_some(j.velocity)
                    }
                    Quantity::Acceleration => d.acceleration,
                    Quantity::Jerk => d.jerk,
                    Quantity::Effort => d.effort,
                })
                .collect();
            let limits: Vec<Option<f64>> = names
                .iter()
                .zip(&robot)
                .map(|(n, r)| over.get(n).copied().or(*r))
                .collect();
            let robot_source = match (q, file) {
                (Quantity::Velocity, _) | (Quantity::Effort, None) => "URDF".to_string(),
                (_, Some(f)) => f.to_string(),
                (_, None) => "none".to_string(),
            };
            let source = if over.is_empty() {
                robot_source
            } else if robot.iter().any(Option::is_some) {
                format!("settings (dynamics.limits.{q}) over {robot_source}")
            } else {
                format!("settings (dynamics.limits.{q})")
            };
            if q == Quantity::Effort && !has_inertia {
                skipped.push(
                    "effort: the URDF has no inertial data, so no torque is computed".to_string(),
                );
            } else if limits.iter().all(Option::is_none) {
                let why = file.map_or_else(
                    || "the robot has no limits file".to_string(),
                    |f| format!("the robot's limits ({f}) give none"),
                );
                skipped.push(format!(
                    "{q}: no limit for any joint ({why}; dynamics.limits.{q} can add them)"
                ));
            } else if let Some(k) = limits.iter().position(Option::is_none) {
                skipped.push(format!(
                    "{q} of {}: no limit (the other joints are checked)",
                    names[k]
                ));
            }
            quantities.push(QuantityLimits {
                quantity: q,
                limits,
                factor,
                source,
            });
        }
        let (object, payload) = object_payload(scene, s);
        Ok(Self {
            info: DynamicsInfo {
                joints: names,
                quantities,
                skipped,
                payload_kg: object.map(|p| p.mass),
                payload,
            },
            object,
            has_inertia,
        })
    }

    /// Differentiates `joints` at `times`, runs RNEA with the object held at `tcp_from_object`,
    /// and finds each limited quantity's peak.
    pub fn evaluate(
        &self,
        model: &Model,
        data: &mut Data,
        times: &[f64],
        joints: &[Vec<f64>],
        tcp_from_object: &Pose,
    ) -> DynamicsTrace {
        let mut tr = DynamicsTrace::default();
        differentiate(model, times, joints, &mut tr);
        let torque_limited = self
            .info
            .limits(Quantity::Effort)
            .is_some_and(|l| l.limits.iter().any(Option::is_some));
        if self.has_inertia && torque_limited {
            let payload = self.object.map(|p| p.moved(tcp_from_object));
            // The held object joins the last body once for the whole trajectory.
            let last = last_body(model, payload.as_ref());
            tr.torque = FrameSeries::zeros(joints.len(), model.dof());
            for (k, q) in joints.iter().enumerate() {
                rnea_with_last(
                    model,
                    data,
                    q,
                    &tr.velocity[k],
                    &tr.acceleration[k],
                    &last,
                    &mut tr.torque[k],
                );
            }
        }
        for l in &self.info.quantities {
            let series = match l.quantity {
                Quantity::Velocity => &tr.velocity,
                Quantity::Acceleration => &tr.acceleration,
                Quantity::Jerk => &tr.jerk,
                Quantity::Effort => &tr.torque,
            };
            if let Some(p) = peak(model, l, series) {
                tr.peaks.push(p);
            }
        }
        tr
    }
}

impl DynamicsContext {
    /// Each joint's limit of `q` times its factor.
    fn scaled(&self, q: Quantity) -> Vec<Option<f64>> {
        self.info.limits(q).map_or_else(Vec::new, |l| {
            l.limits.iter().map(|v| v.map(|v| v * l.factor)).collect()
        })
    }

    /// The fastest time law along the path through `joints` (the path model's spline at the
    /// video's `times`) within the scaled limits ([`super::retime`]), or why none exists.
    pub fn retime(
        &self,
        model: &Model,
        data: &mut Data,
        times: &[f64],
        joints: &[Vec<f64>],
        tcp_from_object: &Pose,
        timing: &TimingSettings,
    ) -> Result<super::retime::Retiming, String> {
        let law: Law<_> = super::retime::retime;
        self.along(model, data, times, joints, tcp_from_object, timing, law)
    }

    /// TOPP-RA alone along the same path and limits as [`Self::retime`] (no smooth law): what
    /// `cargo bench --bench plan -- dynamics` times against the target.
    pub fn topp(
        &self,
        model: &Model,
        data: &mut Data,
        times: &[f64],
        joints: &[Vec<f64>],
        tcp_from_object: &Pose,
        timing: &TimingSettings,
    ) -> Result<super::retime::Topp, String> {
        let law: Law<_> = super::retime::topp_ra;
        self.along(model, data, times, joints, tcp_from_object, timing, law)
    }

    /// Runs `law` on the joint path through `joints` at `times` with the scaled limits, the
    /// payload at the TCP and whether torques are limited.
    #[allow(clippy::too_many_arguments)]
    fn along<T>(
        &self,
        model: &Model,
        data: &mut Data,
        times: &[f64],
        joints: &[Vec<f64>],
        tcp_from_object: &Pose,
        timing: &TimingSettings,
        law: Law<T>,
    ) -> Result<T, String> {
        let joints = crate::math::spline::unwrap_continuous(joints, &model.continuous_joints());
        let path =
            crate::math::spline::JointSpline::new(times, &joints).map_err(|e| e.to_string())?;
        let (v, a, j, e) = (
            self.scaled(Quantity::Velocity),
            self.scaled(Quantity::Acceleration),
            self.scaled(Quantity::Jerk),
            self.scaled(Quantity::Effort),
        );
        let torque = self.has_inertia && e.iter().any(Option::is_some);
        let payload = self.object.map(|p| p.moved(tcp_from_object));
        let limits = super::retime::Limits {
            velocity: &v,
            acceleration: &a,
            jerk: &j,
            effort: &e,
        };
        law(
            model,
            data,
            &path,
            &limits,
            payload.as_ref(),
            torque,
            timing.grid_points,
            timing.limit_jerk,
            timing.allow_faster,
        )
        .map_err(|e| e.to_string())
    }
}

/// The stage's verdict under `timing.mode: retime` for a trajectory whose video timing failed
/// (`video`): the retimed duration over the video's against `timing.max_slowdown`, the
/// video's culprit kept in `detail`; without a time law, a failure saying why.
pub fn classify_timing(
    video: StageResult,
    tr: &DynamicsTrace,
    timing: &TimingSettings,
) -> StageResult {
    if video.passed {
        return video;
    }
    let at_video = describe(&video).unwrap_or_else(|| video.quantity.clone());
    match (&tr.retime, &tr.retime_error) {
        (Some(rt), _) => StageResult {
            passed: rt.slowdown <= timing.max_slowdown,
            value: rt.slowdown,
            threshold: timing.max_slowdown,
            // The frame of the video's culprit, which `detail` describes; the bottleneck is named.
            frame: video.frame,
            quantity: format!(
                "retimed duration / video duration <= timing.max_slowdown ({:.3} s for the video's {:.3} s; at the video's pace {at_video}{})",
                rt.duration_s,
                rt.video_duration_s,
                rt.bottleneck.as_ref().map_or_else(String::new, |b| format!(
                    "; bottleneck: {} of {} near frame {} ({:.2}× alone)",
                    b.quantity, b.joint, b.frame, b.slowdown
                ))
            ),
            ..video
        },
        (None, Some(e)) => StageResult {
            quantity: format!(
                "no time law within the limits ({e}); at the video's pace {at_video}"
            ),
            ..video
        },
        (None, None) => video,
    }
}

/// The largest `|x| / limit` of one quantity over frames and joints.
fn peak(model: &Model, l: &QuantityLimits, series: &FrameSeries) -> Option<DynamicsPeak> {
    let mut best: Option<(f64, usize, usize)> = None;
    for (k, row) in series.rows().enumerate() {
        for (j, (x, lim)) in row.iter().zip(&l.limits).enumerate() {
            let Some(lim) = lim else { continue };
            // A non-finite value (degenerate time stamps) is the worst there is.
            let r = if x.is_finite() {
                x.abs() / lim
            } else {
                f64::INFINITY
            };
            if best.is_none_or(|b| r > b.0) {
                best = Some((r, k, j));
            }
        }
    }
    let (_, k, j) = best?;
    Some(DynamicsPeak {
        quantity: l.quantity,
        joint: model.joints[j].name.clone(),
        joint_index: j,
        frame: k,
        value: series[k][j],
        limit: l.limits[j]?,
    })
}

/// Velocities, accelerations and jerks of `joints` at `times` (module docs' scheme) into `tr`.
pub fn differentiate(model: &Model, times: &[f64], joints: &[Vec<f64>], tr: &mut DynamicsTrace) {
    let (n, dof) = (joints.len(), model.dof());
    tr.velocity = FrameSeries::zeros(n, dof);
    tr.acceleration = FrameSeries::zeros(n, dof);
    tr.jerk = FrameSeries::zeros(n, dof);
    if n < 2 || times.len() != n {
        return;
    }
    debug_assert!(joints.iter().all(|q| q.len() == dof));
    let diff = |j: &crate::robot::Joint, a: f64, b: f64| {
        if j.kind == JointKind::Continuous {
            crate::math::wrap_angle(b - a)
        } else {
            b - a
        }
    };
    // Frame by frame (the same operations, in the same order, as per joint).
    for k in 1..n - 1 {
        let (h0, h1) = (times[k] - times[k - 1], times[k + 1] - times[k]);
        let (q0, q1, q2) = (&joints[k - 1], &joints[k], &joints[k + 1]);
        let (v, a) = (&mut tr.velocity[k], &mut tr.acceleration[k]);
        for (j, joint) in model.joints.iter().enumerate() {
            let (d0, d1) = (diff(joint, q0[j], q1[j]), diff(joint, q1[j], q2[j]));
            v[j] = (d0 + d1) / (h0 + h1);
            a[j] = 2.0 * (d1 / h1 - d0 / h0) / (h0 + h1);
        }
    }
    let (ha, hb) = (times[1] - times[0], times[n - 1] - times[n - 2]);
    for (j, joint) in model.joints.iter().enumerate() {
        tr.acceleration[0][j] = 2.0 * diff(joint, joints[0][j], joints[1][j]) / (ha * ha);
        tr.acceleration[n - 1][j] =
            2.0 * diff(joint, joints[n - 1][j], joints[n - 2][j]) / (hb * hb);
    }
    let acc = &tr.acceleration;
    for k in 1..n - 1 {
        let span = times[k + 1] - times[k - 1];
        for ((x, a1), a0) in tr.jerk[k].iter_mut().zip(&acc[k + 1]).zip(&acc[k - 1]) {
            *x = (a1 - a0) / span;
        }
    }
    for j in 0..dof {
        tr.jerk[0][j] = (acc[1][j] - acc[0][j]) / ha;
        tr.jerk[n - 1][j] = (acc[n - 1][j] - acc[n - 2][j]) / hb;
    }
}

/// The factor of `q` in `s`.
pub fn factor(s: &DynamicsSettings, q: Quantity) -> f64 {
    match q {
        Quantity::Velocity => s.velocity,
        Quantity::Acceleration => s.acceleration,
        Quantity::Jerk => s.jerk,
        Quantity::Effort => s.effort,
    }
}

/// The stage's verdict from the peaks under the factors of `s`: the peak nearest (or
/// furthest beyond) its scaled limit decides; it fails when `|x| > limit × factor`. `model`
/// gives the unit of the peak's joint. With no peak (nothing limited) the stage passes with
/// nothing checked.
pub fn classify(model: &Model, peaks: &[DynamicsPeak], s: &DynamicsSettings) -> StageResult {
    let worst = peaks.iter().max_by(|a, b| {
        let ra = a.value.abs() / (a.limit * factor(s, a.quantity));
        let rb = b.value.abs() / (b.limit * factor(s, b.quantity));
        ra.total_cmp(&rb)
    });
    let Some(p) = worst else {
        return StageResult {
            stage: StageId::Dynamics,
            passed: true,
            value: 0.0,
            threshold: 0.0,
            frame: None,
            quantity: "no velocity, acceleration, jerk or effort limit: nothing checked".into(),
            detail: None,
        };
    };
    let prismatic = model
        .joints
        .get(p.joint_index)
        .is_some_and(|j| j.kind == JointKind::Prismatic);
    let unit = p.quantity.unit(prismatic);
    let threshold = p.limit * factor(s, p.quantity);
    let value = p.value.abs();
    StageResult {
        stage: StageId::Dynamics,
        passed: value <= threshold,
        value,
        threshold,
        frame: Some(p.frame),
        quantity: format!(
            "{} of {} ({unit}) <= limit × dynamics.{}",
            p.quantity, p.joint, p.quantity
        ),
        detail: Some(StageDetail {
            joint: Some(p.joint.clone()),
            measure: Some(p.quantity),
            measured: Some(p.value),
            unit: Some(unit.into()),
            bound: Some(p.limit),
            ..StageDetail::default()
        }),
    }
}

/// One line for a rejection: `acceleration of joint_4 at frame 62: 14.2 rad/s² > 10`.
pub fn describe(r: &StageResult) -> Option<String> {
    let d = r.detail.as_ref()?;
    Some(format!(
        "{} of {} at frame {}: {:.4} {} {} {:.4}",
        d.measure?,
        d.joint.as_deref()?,
        r.frame?,
        r.value,
        d.unit.as_deref().unwrap_or(""),
        if r.passed { "<=" } else { ">" },
        r.threshold
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{Robot, TipChoice};

    fn panda() -> Model {
        Robot::load("panda", &TipChoice::Default).unwrap()
    }

    /// On uneven time stamps the scheme is exact where it should be: the velocity of a line,
    /// the acceleration of a parabola (interior frames), the jerk of a cubic on even spacing.
    #[test]
    fn differences_are_exact_on_polynomials() {
        let m = panda();
        let times: Vec<f64> = (0..12)
            .map(|k| 0.05 * k as f64 + 0.01 * (k as f64).sin())
            .collect();
        let joints = |f: &dyn Fn(f64) -> f64| -> Vec<Vec<f64>> {
            times.iter().map(|&t| vec![f(t); m.dof()]).collect()
        };
        let mut tr = DynamicsTrace::default();
        differentiate(&m, &times, &joints(&|t| 0.3 + 0.7 * t), &mut tr);
        for k in 1..11 {
            assert!((tr.velocity[k][2] - 0.7).abs() < 1e-12, "{k}");
        }
        assert_eq!(tr.velocity[0][2], 0.0);
        assert_eq!(tr.velocity[11][2], 0.0);
        differentiate(&m, &times, &joints(&|t| 0.3 - 1.5 * t * t), &mut tr);
        for k in 1..11 {
            assert!((tr.acceleration[k][0] + 3.0).abs() < 1e-9, "{k}");
        }
        let even: Vec<f64> = (0..12).map(|k| 0.04 * k as f64).collect();
        let cubic: Vec<Vec<f64>> = even.iter().map(|&t| vec![2.0 * t * t * t; 7]).collect();
        differentiate(&m, &even, &cubic, &mut tr);
        for k in 2..10 {
            assert!(
                (tr.jerk[k][6] - 12.0).abs() < 1e-6,
                "{k}: {}",
                tr.jerk[k][6]
            );
        }
        // From rest: a parabola starting at t = 0 has its acceleration at frame 0 too.
        let p: Vec<Vec<f64>> = even.iter().map(|&t| vec![0.5 * 4.0 * t * t; 7]).collect();
        differentiate(&m, &even, &p, &mut tr);
        assert!((tr.acceleration[0][1] - 4.0).abs() < 1e-9);
    }

    /// A factor change moves the verdict exactly at `|x| = limit × factor`.
    #[test]
    fn classify_compares_with_the_scaled_limit() {
        let m = panda();
        let peaks = vec![
            DynamicsPeak {
                quantity: Quantity::Velocity,
                joint: "panda_joint2".into(),
                joint_index: 1,
                frame: 3,
                value: -1.0,
                limit: 2.0,
            },
            DynamicsPeak {
                quantity: Quantity::Acceleration,
                joint: "panda_joint4".into(),
                joint_index: 3,
                frame: 62,
                value: 14.2,
                limit: 12.5,
            },
        ];
        let mut s = DynamicsSettings::default();
        let r = classify(&m, &peaks, &s);
        assert!(!r.passed);
        assert_eq!(r.frame, Some(62));
        assert_eq!(r.threshold, 12.5);
        assert_eq!(
            describe(&r).unwrap(),
            "acceleration of panda_joint4 at frame 62: 14.2000 rad/s² > 12.5000"
        );
        for f in [1.13, 1.136, 1.14] {
            s.acceleration = f;
            let r = classify(&m, &peaks, &s);
            assert_eq!(r.threshold, 12.5 * f);
            assert_eq!(r.passed, 14.2 <= 12.5 * f, "{f}");
        }
        s.acceleration = 2.0;
        s.velocity = 0.4;
        let r = classify(&m, &peaks, &s);
        assert!(!r.passed);
        assert_eq!(r.detail.unwrap().measure, Some(Quantity::Velocity));
        assert!(classify(&m, &[], &s).passed);
    }
}

//! Whole-scene diagnosis. When nearly every candidate fails an early stage, the usual cause is
//! a convention mismatch rather than the robot: approach along x instead of z, millimetres,
//! wxyz quaternions, transposed rotation blocks, the gripper base given instead of the TCP, or
//! grasps in the object frame. Each alternative that can be tested on the scene alone is
//! re-run through the early stages (workspace, QGMM, start IK); poses in a camera frame need a
//! camera-to-base transform the scene lacks, so that one is only reported as a suspicion.
//!
//! It also runs whenever nothing survives, whatever the stage, and then checks the tool frame:
//! whether the tool's collision bodies extend along the TCP's −z (grasps approach along +z, so
//! the hand must lie behind the TCP; a tip whose tool points along +x needs a rotated
//! `--tcp-offset`), and whether most candidates that reach `collision` fail it with a tool
//! body (a TCP at the flange, short of the fingertips).

use super::gate::{GateContext, qgmm_passes, workspace_stage};
use super::trace::{CandidateTrace, Diagnosis, DiagnosisFinding, StageId};
use crate::math::{Mat3, Pose, Vec3, quat};
use crate::robot::{self, Data, IkOptions};
use crate::scene::Scene;

const EARLY: [StageId; 3] = [StageId::Workspace, StageId::Qgmm, StageId::StartIk];

/// Fraction of candidates that must fail an early stage for the diagnosis to run.
pub(crate) const TRIGGER_FRACTION: f64 = 0.9;

fn early_pass(ctx: &GateContext<'_>, data: &mut Data, object: &[Pose], grasps: &[Pose]) -> usize {
    let ik = &ctx.settings.ik;
    let opts = IkOptions {
        restarts: ik.start_restarts.min(4),
        max_iters: ik.max_iters,
        seed: ctx.settings.seed,
        l0_m: ctx.settings.l0_m,
        limit_zone: ik.limit_zone,
        limit_gain: ik.limit_gain,
        limit_iters: ik.limit_iters,
        ..IkOptions::default()
    };
    let mut q = vec![0.0; ctx.model.dof()];
    grasps
        .iter()
        .filter(|g| {
            let tcp = super::fuse::fuse(object, g);
            if !workspace_stage(ctx, &tcp).passed || !qgmm_passes(ctx, &tcp) {
                return false;
            }
            let r = robot::solve_into(ctx.model, data, &tcp[0], &ctx.home, &opts, &mut q);
            r.pos_err <= ik.endpoint_pos_m && r.rot_err <= ik.endpoint_rot_rad
        })
        .count()
}

fn reinterpret_wxyz(scene: &Scene) -> Option<(Vec<Pose>, Vec<Pose>)> {
    let f = &scene.file;
    let conv = |p: &crate::scene::PoseFile| -> Option<Pose> {
        let pos = p.position?;
        let q = p.quaternion_xyzw?;
        let q = quat::normalize([q[1], q[2], q[3], q[0]])?;
        Some(Pose::from_pos_quat(pos, q))
    };
    let obj: Option<Vec<Pose>> = f.trajectory.iter().map(|t| conv(&t.pose)).collect();
    let gr: Option<Vec<Pose>> = f.grasps.iter().map(|g| conv(&g.pose)).collect();
    Some((obj?, gr?))
}

fn uses_matrices(scene: &Scene) -> bool {
    scene.file.grasps.iter().any(|g| g.pose.matrix.is_some())
        || scene
            .file
            .trajectory
            .iter()
            .any(|t| t.pose.matrix.is_some())
}

/// Runs the diagnosis when at least [`TRIGGER_FRACTION`] of the candidates fail an early stage.
pub(crate) fn diagnose(
    ctx: &GateContext<'_>,
    scene: &Scene,
    cands: &[CandidateTrace],
) -> Option<Diagnosis> {
    if cands.is_empty() {
        return None;
    }
    let early_fail = cands
        .iter()
        .filter(|c| c.verdict.stage().is_some_and(|s| EARLY.contains(&s)))
        .count();
    let none_pass = cands.iter().all(|c| !c.verdict.passed());
    let early = (early_fail as f64) >= TRIGGER_FRACTION * cands.len() as f64;
    if !early && !none_pass {
        return None;
    }
    if !early {
        // Only the late stages fail: the convention tests measure the early ones and say
        // nothing here; the tool frame is what to check.
        let findings = tool_findings(ctx, cands);
        return Some(late_diagnosis(cands, findings));
    }
    let mut data = Data::new(ctx.model);
    let grasps: Vec<Pose> = scene.grasps.iter().map(|g| g.pose).collect();
    let obj = &scene.object;
    let as_given = cands.len() - early_fail;
    let mut findings = Vec::new();
    let mut test = |id: &str, desc: String, object: &[Pose], g: &[Pose]| {
        let n = early_pass(ctx, &mut data, object, g);
        findings.push(DiagnosisFinding {
            id: id.into(),
            description: desc,
            passing_early_stages: Some(n),
            would_fix: n > as_given && n >= (cands.len() / 5).max(1),
        });
    };
    // Approach along +x (graspnet / AnyGrasp convention) instead of +z.
    let ry = Mat3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
    let gx: Vec<Pose> = grasps
        .iter()
        .map(|g| g.mul(&Pose::new(ry, Vec3::zeros())))
        .collect();
    test("approach_x", "grasp frames approach along +x (graspnet/AnyGrasp) rather than +z: rotate each grasp by Ry(+90 deg)".into(), obj, &gx);
    // Millimetres.
    let mm = |p: &Pose| Pose::new(p.rot, p.pos * 1e-3);
    let om: Vec<Pose> = obj.iter().map(mm).collect();
    let gm: Vec<Pose> = grasps.iter().map(mm).collect();
    test(
        "millimetres",
        "positions are in millimetres: divide every position by 1000".into(),
        &om,
        &gm,
    );
    // wxyz quaternions.
    if let Some((o, g)) = reinterpret_wxyz(scene) {
        test(
            "wxyz",
            "quaternions were written [w, x, y, z]: read them as such".into(),
            &o,
            &g,
        );
    }
    // Transposed rotation blocks (column-major rotation with the translation in the last column).
    if uses_matrices(scene) {
        let tr = |p: &Pose| Pose::new(p.rot.transpose(), p.pos);
        let o: Vec<Pose> = obj.iter().map(tr).collect();
        let g: Vec<Pose> = grasps.iter().map(tr).collect();
        test(
            "transposed_rotation",
            "matrices were written column-major: transpose each rotation block".into(),
            &o,
            &g,
        );
    }
    // Gripper base instead of the TCP: the TCP lies a depth d further along +z.
    for d in [ctx.settings.l0_m, 0.1034] {
        let g: Vec<Pose> = grasps
            .iter()
            .map(|p| p.mul(&Pose::from_translation(Vec3::new(0.0, 0.0, d))))
            .collect();
        test(
            "depth_offset",
            format!("grasps are the gripper base, not the TCP: move each {d:.4} m along its +z"),
            obj,
            &g,
        );
    }
    // Grasps in the object frame.
    let g: Vec<Pose> = grasps.iter().map(|p| obj[0].mul(p)).collect();
    test(
        "object_frame",
        "grasps are in the object frame: pre-multiply by the first object pose".into(),
        obj,
        &g,
    );
    findings.sort_by(|a, b| {
        b.passing_early_stages
            .cmp(&a.passing_early_stages)
            .then(a.id.cmp(&b.id))
    });
    // Camera frame: only a suspicion (no camera-to-base transform in the scene).
    let below = scene
        .object
        .iter()
        .filter(|p| p.pos.z < ctx.table_z)
        .count();
    let far = scene
        .object
        .iter()
        .filter(|p| (p.pos - ctx.shell.shoulder).norm() > ctx.shell.max_reach)
        .count();
    if !findings.iter().any(|f| f.would_fix) && (below > 0 || far > 0) {
        findings.push(DiagnosisFinding {
            id: "camera_frame".into(),
            description: format!(
                "{below} object frames lie below the table and {far} beyond the robot's reach: the poses may be in the camera frame; convert them with the camera-to-base transform (not testable without it)"
            ),
            passing_early_stages: None,
            would_fix: false,
        });
    }
    findings.extend(tool_findings(ctx, cands));
    let fixes: Vec<&DiagnosisFinding> = findings.iter().filter(|f| f.would_fix).collect();
    let summary = if let Some(best) = fixes.first() {
        format!(
            "{early_fail} of {} candidates fail at workspace/qgmm/start_ik. Most likely: {} ({} would pass the early stages instead of {as_given}).",
            cands.len(),
            best.description,
            best.passing_early_stages.unwrap_or(0)
        )
    } else {
        format!(
            "{early_fail} of {} candidates fail at workspace/qgmm/start_ik, and no tested convention change helps: the task is likely out of this robot's reach as placed{}.",
            cands.len(),
            if findings.iter().any(|f| f.id == "camera_frame") {
                ", or the poses are in the camera frame"
            } else {
                ""
            }
        )
    };
    Some(Diagnosis {
        trigger: format!(
            "{early_fail}/{} candidates rejected at an early stage (>= {:.0} %)",
            cands.len(),
            TRIGGER_FRACTION * 100.0
        ),
        passing_as_given: as_given,
        findings,
        summary,
    })
}

/// The diagnosis of a scene where no candidate survives but most pass the early stages: where
/// they fail, and the tool-frame findings.
fn late_diagnosis(cands: &[CandidateTrace], findings: Vec<DiagnosisFinding>) -> Diagnosis {
    let mut at: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
    for c in cands {
        if let Some(s) = c.verdict.stage() {
            *at.entry(s.as_str()).or_default() += 1;
        }
    }
    let (stage, k) = at
        .iter()
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
        .map_or(("-", 0), |(s, k)| (*s, *k));
    let summary = format!(
        "no candidate survives; {k} of {} fail at {stage}.{}",
        cands.len(),
        findings
            .first()
            .map_or(String::new(), |f| format!(" Likely: {}.", f.description))
    );
    let passing_as_given = cands
        .iter()
        .filter(|c| !c.verdict.stage().is_some_and(|s| EARLY.contains(&s)))
        .count();
    Diagnosis {
        trigger: format!("no candidate of {} survives", cands.len()),
        passing_as_given,
        findings,
        summary,
    }
}

/// The tool-frame checks (see the module documentation), as suspicions (not re-run).
fn tool_findings(ctx: &GateContext<'_>, cands: &[CandidateTrace]) -> Vec<DiagnosisFinding> {
    let mut out = Vec::new();
    let Some(cc) = &ctx.collision else {
        return out;
    };
    let g = &cc.geometry;
    let tool: Vec<usize> = (0..g.bodies.len()).filter(|&i| g.bodies[i].tool).collect();
    if tool.is_empty() {
        return out;
    }
    // Where the tool's bodies lie in the TCP frame, at the home configuration.
    let mut data = Data::new(ctx.model);
    let mut gdata = crate::robot::collision::GeometryData::new(g);
    crate::robot::collision::place(ctx.model, g, &mut data, &mut gdata, &ctx.home);
    // Each body's bounding-sphere centre (the middle of its geometry), weighted by its volume.
    let inv = data.tcp.inverse();
    let at = |i: usize| inv.transform_point(&gdata.centers[i]);
    let w = |i: usize| g.bodies[i].bound_radius.powi(3);
    let total: f64 = tool.iter().map(|&i| w(i)).sum();
    let centre = tool
        .iter()
        .map(|&i| at(i) * w(i))
        .fold(Vec3::zeros(), |a, p| a + p)
        / total.max(f64::MIN_POSITIVE);
    let n = centre.norm();
    let k = centre.iamax();
    if n > 0.01 && -centre.z < 0.7 * n && k != 2 {
        let axis = ["x", "y", "z"][k];
        let positive = centre[k] > 0.0;
        let sign = if positive { "+" } else { "-" };
        // The fingertips: as far along the tool's axis as its bodies reach.
        let reach = tool
            .iter()
            .map(|&i| at(i)[k].abs() + g.bodies[i].bound_radius)
            .fold(0.0, f64::max);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        // The rotation taking the TCP's +z onto the tool's axis.
        let q = match (k, positive) {
            (0, true) => [0.0, h, 0.0, h],
            (0, false) => [0.0, -h, 0.0, h],
            (_, true) => [-h, 0.0, 0.0, h],
            (_, false) => [h, 0.0, 0.0, h],
        };
        let mut p = [0.0; 3];
        p[k] = if positive { reach } else { -reach };
        out.push(DiagnosisFinding {
            id: "tool_axis".into(),
            description: format!(
                "the tool extends along {sign}{axis} of the TCP frame ({:.0} mm), but grasps approach along the TCP's +z with the hand behind it: the tip's approach axis is {sign}{axis}; give the TCP offset a rotation onto it, e.g. --tcp-offset {:.3},{:.3},{:.3},{:.4},{:.4},{:.4},{:.4} (the fingertips' end; check the depth), or the scene's robot.tcp_offset",
                n * 1e3,
                p[0],
                p[1],
                p[2],
                q[0],
                q[1],
                q[2],
                q[3]
            ),
            passing_early_stages: None,
            would_fix: false,
        });
    }
    // Candidates failing `collision` with a tool body.
    let labels = g.labels();
    let reached = cands
        .iter()
        .filter(|c| {
            c.collision
                .as_ref()
                .and_then(|x| x.worst.as_ref())
                .is_some()
        })
        .count();
    let by_tool = cands
        .iter()
        .filter(|c| c.verdict.stage() == Some(StageId::Collision))
        .filter_map(|c| c.collision.as_ref()?.worst.as_ref())
        .filter(|w| {
            [&w.a, &w.b].iter().any(|n| {
                labels
                    .iter()
                    .position(|l| l == *n)
                    .is_some_and(|i| g.bodies[i].tool)
            })
        })
        .count();
    if reached > 0 && 2 * by_tool > reached {
        // How far the tool extends past the TCP along +z: where the fingertips would be.
        let reach = tool
            .iter()
            .map(|&i| at(i).z + g.bodies[i].bound_radius)
            .fold(f64::NEG_INFINITY, f64::max);
        out.push(DiagnosisFinding {
            id: "tool_collision".into(),
            description: format!(
                "{by_tool} of the {reached} candidates checked for collision fail it with a tool body: the TCP is likely short of the fingertips (at the flange); give --tcp-offset the fingertip centre (the tool's bodies reach {:.0} mm along +z of the TCP)",
                reach.max(0.0) * 1e3
            ),
            passing_early_stages: None,
            would_fix: false,
        });
    }
    out
}

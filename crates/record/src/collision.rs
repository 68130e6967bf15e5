//! The `collision` stage in the recording: the robot's collision geometry along the selected
//! trajectory (`world/collision/robot`, one entity per body: hide it with its eye icon), the
//! offending pair of every candidate rejected at `collision`, drawn at its failing frame
//! (`world/collision/rejected/<id>`: both bodies in red and the segment between the closest
//! points), and the selected candidate's closest-pair distance per frame
//! and the distance it must keep (`collision/series/{distance_m, required_m}`).

use rerun::{
    Color, LineStrips3D, Points3D, Quaternion, RecordingStream, Scalars, TimeColumn, Transform3D,
};

use super::shapes::{f3, log_shape, pose_transform, quat_of};
use physv2a_core::plan::candidate::row_pose;
use physv2a_core::plan::{StageId, Trace};
use physv2a_core::robot::RobotView;

/// Logs everything above for `t` (nothing when the stage did not run).
pub(crate) fn log_collision(
    rec: &RecordingStream,
    t: &Trace,
    robot: Option<RobotView<'_>>,
) -> rerun::RecordingStreamResult<()> {
    if !t.settings.collision_stage {
        return Ok(());
    }
    let Some(robot) = robot else {
        return Ok(());
    };
    if robot.geometry.is_empty() {
        return Ok(());
    }
    let labels = robot.geometry.labels();
    log_selected(rec, t, robot, &labels)?;
    log_rejected(rec, t, robot, &labels)
}

fn log_selected(
    rec: &RecordingStream,
    t: &Trace,
    robot: RobotView<'_>,
    labels: &[String],
) -> rerun::RecordingStreamResult<()> {
    // The bodies' frames come with the trace (computed once, by the planner).
    let Some(track) = &t.bodies else {
        return Ok(());
    };
    let geometry = robot.geometry;
    if track.labels != labels {
        return Ok(());
    }
    let n = track.frames.len();
    let frames = TimeColumn::new_sequence("frame", 0..n as i64);
    let secs = TimeColumn::new_duration_secs("time_s", t.times.iter().copied().take(n));
    // Faint over a drawn visual (the arm a reviewer knows stays visible), stronger without one.
    let has_visual = robot.visual.is_some_and(|v| !v.bodies.is_empty());
    let color = Color::from_unmultiplied_rgba(255, 170, 60, if has_visual { 28 } else { 70 });
    for (i, (b, label)) in geometry.bodies.iter().zip(labels).enumerate() {
        let path = format!("world/collision/robot/{}", label.replace(['[', ']'], "_"));
        log_shape(
            rec,
            path.as_str(),
            b,
            &format!("{label} ({})", b.geometry.kind()),
            color,
            false,
        )?;
        let trans: Vec<[f32; 3]> = track.frames.iter().map(|p| f3(&p[i][..3])).collect();
        let rots: Vec<Quaternion> = track
            .frames
            .iter()
            .map(|p| quat_of(&row_pose(&p[i])))
            .collect();
        rec.send_columns(
            path.as_str(),
            [frames.clone(), secs.clone()],
            Transform3D::update_fields()
                .with_many_translation(trans)
                .with_many_quaternion(rots)
                .columns_of_unit_batches()?,
        )?;
    }
    // Distance of the closest pair per frame (the stage's measurement, from the trace).
    if let Some(ct) = t.selected_candidate().and_then(|c| c.collision.as_ref())
        && ct.distance.len() == n
    {
        let required: Vec<f64> = ct
            .distance
            .iter()
            .zip(&ct.clearance)
            .map(|(d, c)| d - c)
            .collect();
        for (name, v) in [("distance_m", &ct.distance), ("required_m", &required)] {
            rec.send_columns(
                format!("collision/series/{name}"),
                [frames.clone(), secs.clone()],
                Scalars::new(v.iter().copied()).columns_of_unit_batches()?,
            )?;
        }
    }
    Ok(())
}

fn log_rejected(
    rec: &RecordingStream,
    t: &Trace,
    robot: RobotView<'_>,
    labels: &[String],
) -> rerun::RecordingStreamResult<()> {
    let geometry = robot.geometry;
    let red = Color::from_unmultiplied_rgba(235, 40, 60, 150);
    for c in &t.candidates {
        if c.verdict.stage() != Some(StageId::Collision) {
            continue;
        }
        let Some(w) = c.collision.as_ref().and_then(|x| x.worst.as_ref()) else {
            continue;
        };
        let base = format!("world/collision/rejected/{}", c.id);
        // At the failing frame on the `frame` timeline (and every later one); a contact
        // between waypoints also at its exact time on `time_s`.
        rec.set_time_sequence("frame", w.frame as i64);
        if let (Some(at), Some(t0)) = (w.frame_at, t.times.get(w.frame)) {
            let t1 = t.times.get(w.frame + 1).copied().unwrap_or(*t0);
            let secs = t0 + (at - w.frame as f64) * (t1 - t0);
            rec.set_duration_secs("time_s", secs);
        }
        let r = (|| {
            // The bodies' frames at the failing waypoint come with the trace's witness.
            // An offending obstacle: drawn in red where it stands.
            for (side, name) in [("a", &w.a), ("b", &w.b)] {
                let Some(o) = name
                    .strip_prefix("obstacle:")
                    .and_then(|id| t.obstacles.iter().find(|o| o.id == id))
                else {
                    continue;
                };
                super::shapes::log_obstacle(
                    rec,
                    &rerun::EntityPath::from(format!("{base}/{side}")),
                    o,
                    red,
                    false,
                )?;
            }
            for (side, name, pose) in [("a", &w.a, &w.pose_a), ("b", &w.b, &w.pose_b)] {
                let (Some(i), Some(pose)) = (labels.iter().position(|l| l == name), pose) else {
                    continue;
                };
                let path = format!("{base}/{side}");
                log_shape(rec, path.as_str(), &geometry.bodies[i], name, red, false)?;
                rec.log(path.as_str(), &pose_transform(&row_pose(pose)))?;
            }
            let at = match w.frame_at {
                Some(at) => format!(
                    "between frames {} and {} (at {at:.2})",
                    w.frame,
                    w.frame + 1
                ),
                None => format!("at frame {}", w.frame),
            };
            let label = format!(
                "#{} {} – {}: {:.1} mm (needs {:.1}) {at}",
                c.id,
                w.a,
                w.b,
                w.distance * 1e3,
                w.required * 1e3,
            );
            rec.log(
                format!("{base}/closest").as_str(),
                &LineStrips3D::new([[f3(&w.point_a), f3(&w.point_b)]])
                    .with_colors([Color::from_rgb(255, 60, 60)])
                    .with_radii([0.003])
                    .with_labels([label]),
            )?;
            rec.log(
                format!("{base}/points").as_str(),
                &Points3D::new([f3(&w.point_a), f3(&w.point_b)])
                    .with_colors([Color::from_rgb(255, 60, 60)])
                    .with_radii([0.006]),
            )
        })();
        rec.reset_time();
        r?;
    }
    Ok(())
}

//! Shapes the recorder draws in more than one place: a robot collision body, an obstacle.

use rerun::{
    Boxes3D, Capsules3D, Color, Cylinders3D, Ellipsoids3D, Mesh3D, Quaternion, RecordingStream,
    Transform3D,
};

use physv2a_core::math::{Pose, quat};
use physv2a_core::plan::candidate::row_pose as pose_of;
use physv2a_core::robot::collision::{Body, Geometry};

pub(crate) fn f3(v: &[f64]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

pub(crate) fn quat_of(p: &Pose) -> Quaternion {
    Quaternion::from_xyzw(quat::canonical_w_positive(quat::from_rotation(&p.rot)).map(|v| v as f32))
}

/// Logs the body's shape (static, in its own frame) at `path`, unlabelled and filled (the
/// robot's drawing where a link has no visual).
pub(crate) fn log_body_shape(
    rec: &RecordingStream,
    path: &rerun::EntityPath,
    b: &Body,
    label: &str,
    color: Color,
) -> rerun::RecordingStreamResult<()> {
    log_shape(rec, path.clone(), b, label, color, false)
}

/// Logs the body's shape (static, in its own frame) at `path`.
pub(crate) fn log_shape(
    rec: &RecordingStream,
    path: impl Into<rerun::EntityPath>,
    b: &Body,
    label: &str,
    color: Color,
    show_label: bool,
) -> rerun::RecordingStreamResult<()> {
    match &b.geometry {
        Geometry::Sphere { radius } => rec.log_static(
            path,
            &Ellipsoids3D::from_radii([*radius as f32])
                .with_colors([color])
                .with_labels([label])
                .with_show_labels(show_label),
        ),
        Geometry::Capsule { radius, length } => rec.log_static(
            path,
            &Capsules3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                .with_translations([[0.0, 0.0, -0.5 * *length as f32]])
                .with_colors([color])
                .with_labels([label])
                .with_show_labels(show_label),
        ),
        Geometry::Cylinder { radius, length } => rec.log_static(
            path,
            &Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                .with_colors([color])
                .with_labels([label])
                .with_show_labels(show_label),
        ),
        Geometry::Box { size } => rec.log_static(
            path,
            &Boxes3D::from_sizes([f3(size)])
                .with_colors([color])
                .with_labels([label])
                .with_show_labels(show_label),
        ),
        Geometry::Mesh { .. } => {
            let Some((v, f)) = b.hull_triangles() else {
                return Ok(());
            };
            rec.log_static(
                path,
                &Mesh3D::new(v.iter().map(|p| f3(p)))
                    .with_triangle_indices(f)
                    .with_albedo_factor(color.0),
            )
        }
        // Robot bodies are never voxels (a point cloud is an obstacle).
        Geometry::Voxels { .. } => Ok(()),
    }
}

pub(crate) fn pose_transform(p: &Pose) -> Transform3D {
    Transform3D::from_translation_rotation(f3(p.pos.as_slice()), quat_of(p))
}

/// One obstacle at `path`: its pose and its shape, in `color`; `fixed` logs it static (the
/// scene's), else at the current time (a rejection's highlight).
pub(crate) fn log_obstacle(
    rec: &RecordingStream,
    path: &rerun::EntityPath,
    o: &physv2a_core::plan::trace::ObstacleTrace,
    color: Color,
    fixed: bool,
) -> rerun::RecordingStreamResult<()> {
    let log = |a: &dyn rerun::AsComponents| {
        if fixed {
            rec.log_static(path.clone(), a)
        } else {
            rec.log(path.clone(), a)
        }
    };
    log(&pose_transform(&pose_of(&o.pose)))?;
    // The id alone: a cell full of furniture stays readable.
    let label = o.id.clone();
    let r = o.radius_m.unwrap_or(0.0) as f32;
    let l = o.length_m.unwrap_or(0.0) as f32;
    match o.shape.as_str() {
        "box" => log(&Boxes3D::from_sizes([f3(&o.size_m.unwrap_or_default())])
            .with_colors([color])
            .with_fill_mode(rerun::FillMode::Solid)
            .with_labels([label])),
        "sphere" => log(&Ellipsoids3D::from_radii([r])
            .with_colors([color])
            .with_fill_mode(rerun::FillMode::Solid)
            .with_labels([label])),
        "cylinder" => log(&rerun::Cylinders3D::from_lengths_and_radii([l], [r])
            .with_colors([color])
            .with_fill_mode(rerun::FillMode::Solid)
            .with_labels([label])),
        "capsule" => log(&rerun::Capsules3D::from_lengths_and_radii([l], [r])
            .with_translations([[0.0, 0.0, -0.5 * l]])
            .with_colors([color])
            .with_fill_mode(rerun::FillMode::Solid)
            .with_labels([label])),
        "voxels" => match &o.voxels {
            // The merged boxes, one colour, unlabelled but for the first (the cloud's id).
            Some(v) => log(&Boxes3D::from_mins_and_sizes(
                v.boxes
                    .iter()
                    .map(|b| [b[0] as f32, b[1] as f32, b[2] as f32]),
                v.boxes.iter().map(|b| {
                    [
                        (b[3] - b[0]) as f32,
                        (b[4] - b[1]) as f32,
                        (b[5] - b[2]) as f32,
                    ]
                }),
            )
            .with_colors([color])
            .with_fill_mode(rerun::FillMode::Solid)
            .with_labels(std::iter::once(label).chain(std::iter::repeat_n(
                String::new(),
                v.boxes.len().saturating_sub(1),
            )))),
            None => Ok(()),
        },
        _ => match &o.hull {
            Some((v, f)) => log(&rerun::Mesh3D::new(v.iter().map(|p| f3(p)))
                .with_triangle_indices(f.iter().copied())
                .with_albedo_factor(color.0)),
            None => Ok(()),
        },
    }
}

//! A run's point-cloud obstacles: each of the scene's clouds without the points that are the
//! table's, the object's or the robot's own, voxelised ([`crate::robot::collision::voxels`]).
//!
//! A point is removed, in this order, when it lies at or below the table plane plus
//! `collision.cloud_table_margin_m`; within `collision.cloud_object_margin_m` of the object's
//! geometry at frame 0 (clouds with `exclude_object`, the default); within
//! `collision.cloud_robot_margin_m` of a robot collision body at the IK home (the scene gives
//! no start configuration: the home is where the run's start IK begins). The rest are
//! voxelised in the cloud's own frame. The result depends on the robot, the home, the table
//! height and the three margins; a scene keeps the last one it built for them, so a panel
//! re-run that changes another setting does not voxelise again.

use std::sync::Arc;

use rayon::prelude::*;

use super::Settings;
use crate::robot::collision::voxels::{CloudCounts, Near, occupied};
use crate::robot::collision::{GeometryData, GeometryModel, HeldObject, Obstacle, place};
use crate::robot::{Data, Model};
use crate::scene::{Scene, Shape};

/// The scene's point clouds as obstacles for a run of the robot (`model`, `geometry`) from
/// `home` over a table at `table_z` (one per cloud with an occupied voxel, in scene order).
pub fn cloud_obstacles(
    scene: &Scene,
    model: &Model,
    geometry: &Arc<GeometryModel>,
    home: &[f64],
    table_z: f64,
    settings: &Settings,
) -> Arc<Vec<Obstacle>> {
    if scene.clouds.is_empty() {
        return Arc::new(Vec::new());
    }
    let c = &settings.collision;
    // What the obstacles depend on: the geometry, the home, the table and the margins.
    let mut key = vec![
        Arc::as_ptr(geometry) as usize as u64,
        table_z.to_bits(),
        c.cloud_table_margin_m.to_bits(),
        c.cloud_object_margin_m.to_bits(),
        c.cloud_robot_margin_m.to_bits(),
    ];
    key.extend(home.iter().map(|q| q.to_bits()));
    let mut cache = scene
        .cloud_cache
        .0
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some((k, v)) = cache.as_ref()
        && *k == key
    {
        return Arc::clone(v);
    }
    let built = Arc::new(build(scene, model, geometry, home, table_z, settings));
    *cache = Some((key, Arc::clone(&built)));
    built
}

fn build(
    scene: &Scene,
    model: &Model,
    geometry: &GeometryModel,
    home: &[f64],
    table_z: f64,
    settings: &Settings,
) -> Vec<Obstacle> {
    let c = &settings.collision;
    let robot = if geometry.bodies.is_empty() || home.len() != model.dof() {
        Near::default()
    } else {
        let mut data = Data::new(model);
        let mut gdata = GeometryData::new(geometry);
        place(model, geometry, &mut data, &mut gdata, home);
        Near::robot(geometry, &gdata)
    };
    let object = match (&scene.file.object, scene.object.first()) {
        (Some(o), Some(at)) => {
            let held = match o.shape {
                Shape::Box => HeldObject::cuboid(o.size_m, crate::math::Pose::IDENTITY),
                Shape::Cylinder => {
                    HeldObject::cylinder(o.size_m[0], o.size_m[2], crate::math::Pose::IDENTITY)
                }
            };
            Some(Near::default().with_object(&held, at))
        }
        _ => None,
    };
    let mut out = Vec::new();
    for cloud in &scene.clouds {
        let object = object.as_ref().filter(|_| cloud.exclude_object);
        // 0 kept, 1 table, 2 object, 3 robot: per point, in order (rayon keeps the order).
        let fate: Vec<u8> = cloud
            .points
            .par_iter()
            .with_min_len(4096)
            .map(|p| {
                let b = cloud.frame.transform_point(p);
                if b.z <= table_z + c.cloud_table_margin_m {
                    1
                } else if object.is_some_and(|o| o.within(&b, c.cloud_object_margin_m)) {
                    2
                } else if robot.within(&b, c.cloud_robot_margin_m) {
                    3
                } else {
                    0
                }
            })
            .collect();
        let count = |k: u8| fate.iter().filter(|f| **f == k).count();
        let counts = CloudCounts {
            read: cloud.read,
            cropped: cloud.read - cloud.points.len(),
            table: count(1),
            object: count(2),
            robot: count(3),
            kept: count(0),
        };
        let kept = cloud
            .points
            .iter()
            .zip(&fate)
            .filter(|(_, f)| **f == 0)
            .map(|(p, _)| *p);
        let cells = occupied(kept, cloud.voxel_m);
        if let Some(mut o) = Obstacle::voxels(
            cloud.id.clone(),
            cloud.frame,
            cloud.voxel_m,
            &cells,
            counts.kept,
        ) {
            o.cloud = Some(counts);
            out.push(o);
        }
    }
    out
}

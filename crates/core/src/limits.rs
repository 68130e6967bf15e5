//! Limits on every size and count a user controls, so that no input file, setting or flag can
//! crash the program, exhaust the machine or keep it busy for long. Each is refused with exit
//! code 2 naming the key and the limit. They are chosen so that the largest legitimate use fits
//! (the README lists them with that use).

/// Largest input file read (bytes): scenes, settings, sessions, URDFs, masks, import files.
/// A 100,000-frame scene with 1,000 grasps is about 30 MB.
pub const MAX_FILE_BYTES: u64 = 256 * 1024 * 1024;
/// Deepest nesting of JSON, XML (URDF) and YAML input. Real files nest fewer than 20 levels.
pub const MAX_NESTING: usize = 128;
/// YAML aliases expanded per file (a "billion laughs" file is refused, not expanded).
pub const MAX_YAML_ALIASES: usize = 10_000;
/// YAML nodes built per file after alias expansion.
pub const MAX_YAML_NODES: usize = 5_000_000;
/// Movable joints on a chain (and URDF joints or links in a file).
pub const MAX_JOINTS: usize = 64;
/// URDF elements in a file (links + joints).
pub const MAX_URDF_ELEMENTS: usize = 10_000;
/// Frames of an object trajectory.
pub const MAX_FRAMES: usize = 100_000;
/// Grasp candidates in a scene.
pub const MAX_GRASPS: usize = 10_000;
/// Obstacles in one scene.
pub const MAX_OBSTACLES: usize = 10_000;
/// Points of one point cloud (a 1280 × 720 depth image has 0.9 million).
pub const MAX_CLOUD_POINTS: usize = 20_000_000;
/// Occupied voxels of one point cloud after filtering (each is a box the collision stage may
/// visit; at 1 cm, a cloud covering a 2 m × 2 m table to 0.5 m is about 40,000 surface cells).
pub const MAX_CLOUD_VOXELS: usize = 2_000_000;
/// Voxels along one axis of a cloud's grid (its extent over `voxel_m`), as octomap's 16-bit
/// keys: a voxel too small for the cloud's extent is refused.
pub const MAX_VOXELS_PER_AXIS: f64 = 65_536.0;
/// Frames × grasps of a scene (the gate evaluates every grasp at every frame, about 4 µs of
/// CPU each: the largest allowed scene takes about 20 s on two cores).
pub const MAX_CANDIDATE_WAYPOINTS: usize = 10_000_000;
/// `--threads`.
pub const MAX_THREADS: usize = 256;
/// Random restarts of one IK solve (`ik.start_restarts`, `ik.end_restarts`, `robot ik --restarts`).
pub const MAX_RESTARTS: usize = 1_000;
/// Iteration cap of one IK attempt (`ik.max_iters`, `ik.sequential_max_iters`, `ik.limit_iters`).
pub const MAX_IK_ITERS: usize = 10_000;
/// FK samples for the workspace shell (`workspace.reach_samples`).
pub const MAX_REACH_SAMPLES: usize = 10_000_000;
/// QGMM training samples (`qgmm train --samples`).
pub const MAX_QGMM_SAMPLES: usize = 5_000_000;
/// QGMM components (`qgmm train --components`, model files).
pub const MAX_QGMM_COMPONENTS: usize = 512;
/// Draws without a pose above the table after which a sampler gives up.
pub const MAX_SAMPLER_MISSES: usize = 1_000_000;
/// Points of an exported trajectory after resampling (RealMan at 10 ms: about 2.8 hours).
pub const MAX_EXPORT_POINTS: usize = 1_000_000;
/// Poses in a `qgmm score --poses` file.
pub const MAX_POSES: usize = 10_000_000;

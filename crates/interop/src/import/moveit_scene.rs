//! MoveIt's `.scene` text format, as written by "export scene geometry"
//! (`PlanningScene::saveGeometryToStream`, moveit_core/planning_scene/src/planning_scene.cpp)
//! and read by `loadGeometryFromStream`; shapes by geometric_shapes' `saveAsText` /
//! `constructShapeFromText` (src/shape_operations.cpp).
//!
//! ```text
//! scene name
//! * object id
//! px py pz                 ┐ object pose: the newer format only (MoveIt ≥ 1.1); a space on
//! qx qy qz qw              ┘ the line after the first `*` tells the formats apart
//! N                        number of shapes
//! box | sphere | cylinder | mesh   then its numbers: box `sx sy sz`, sphere `r`, cylinder `r l`,
//!                          mesh `nv nt`, nv lines `x y z`, nt lines `i j k`
//! px py pz / qx qy qz qw   the shape's pose (in the object frame in the newer format)
//! r g b a                  colour
//! M                        number of subframes (newer format), then M × (name, pose)
//! .                        end of the scene
//! ```
//!
//! Each shape becomes an obstacle in the base frame (`object pose · shape pose`, the file's
//! frame taken as the robot's base frame); an object with one shape keeps its id, one with
//! several gives `<id>#0`, `<id>#1`, … (so `collision.disabled_obstacles: [<id>]` turns the
//! whole object off). Cones and planes, which the obstacle format has no shape for, and every
//! malformed number, short line or unknown marker are errors naming the line.

use physv2a_core::math::{Pose, quat};
use physv2a_core::{Error, Result};

/// One shape of a `.scene` file.
#[derive(Clone, Debug, PartialEq)]
pub enum SceneShape {
    /// Full extents (m).
    Box([f64; 3]),
    /// Radius (m).
    Sphere(f64),
    /// Radius and length along z (m).
    Cylinder(f64, f64),
    /// Vertices (shape frame) and triangles.
    Mesh(Vec<[f64; 3]>, Vec<[u32; 3]>),
}

/// One shape placed in the base frame, with the id it gets.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObstacle {
    /// The object's name, `#k` appended when the object has several shapes.
    pub id: String,
    /// The shape.
    pub shape: SceneShape,
    /// `base_from_shape`.
    pub pose: Pose,
}

/// The scene's name and its shapes.
#[derive(Clone, Debug, PartialEq)]
pub struct MoveitScene {
    /// The first line.
    pub name: String,
    /// Every shape of every object, in file order.
    pub obstacles: Vec<SceneObstacle>,
}

/// Limits on what one file may declare (a corrupt count must not allocate unboundedly).
const MAX_MESH_VERTICES: usize = 1_000_000;
const MAX_SHAPES: usize = 10_000;

struct Tokens<'a> {
    src: &'a str,
    /// (line number from 1, token).
    toks: Vec<(usize, &'a str)>,
    at: usize,
    last_line: usize,
}

impl<'a> Tokens<'a> {
    fn err(&self, line: usize, msg: impl Into<String>) -> Error {
        Error::invalid(self.src, format!("line {line}"), msg)
    }

    fn next(&mut self, what: &str) -> Result<(usize, &'a str)> {
        match self.toks.get(self.at) {
            Some(&t) => {
                self.at += 1;
                Ok(t)
            }
            None => Err(self.err(
                self.last_line,
                format!("the file ends where {what} was expected"),
            )),
        }
    }

    fn num(&mut self, what: &str) -> Result<f64> {
        let (line, t) = self.next(what)?;
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.err(line, format!("{what}: \"{t}\" is not a finite number"))),
        }
    }

    fn count(&mut self, what: &str, max: usize) -> Result<usize> {
        let (line, t) = self.next(what)?;
        match t.parse::<usize>() {
            Ok(v) if v <= max => Ok(v),
            Ok(v) => Err(self.err(line, format!("{what}: {v} is more than the limit of {max}"))),
            Err(_) => Err(self.err(line, format!("{what}: \"{t}\" is not a count"))),
        }
    }

    fn positive(&mut self, what: &str) -> Result<f64> {
        let line = self.toks.get(self.at).map_or(self.last_line, |t| t.0);
        let v = self.num(what)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(line, format!("{what}: {v} is not a size > 0")))
        }
    }

    /// `x y z` then `qx qy qz qw` (normalised as MoveIt's reader does; a zero quaternion is an
    /// error).
    fn pose(&mut self, what: &str) -> Result<Pose> {
        let line = self.toks.get(self.at).map_or(self.last_line, |t| t.0);
        let p = [
            self.num(&format!("{what} x"))?,
            self.num(&format!("{what} y"))?,
            self.num(&format!("{what} z"))?,
        ];
        let q = [
            self.num(&format!("{what} qx"))?,
            self.num(&format!("{what} qy"))?,
            self.num(&format!("{what} qz"))?,
            self.num(&format!("{what} qw"))?,
        ];
        let n = quat::norm(q);
        if n < 1e-9 {
            return Err(self.err(line, format!("{what}: the quaternion {q:?} is zero")));
        }
        Ok(Pose::from_pos_quat(p, q.map(|v| v / n)))
    }
}

/// Parses a `.scene` file's text; `src` names it in errors.
pub fn parse_moveit_scene(text: &str, src: &str) -> Result<MoveitScene> {
    let mut lines = text.lines();
    let name = lines.next().unwrap_or("").trim().to_owned();
    // The newer format puts the object's pose on the line after the first `*` line.
    let all: Vec<&str> = text.lines().collect();
    let star = all.iter().position(|l| l.trim_start().starts_with('*'));
    let newer = star
        .and_then(|i| all.get(i + 1))
        .is_some_and(|l| l.trim().contains(' '));
    // Tokens with their line numbers; the object id is the rest of a `*` line.
    let mut toks = Vec::new();
    let mut ids: Vec<(usize, String)> = Vec::new();
    for (k, l) in all.iter().enumerate().skip(1) {
        let t = l.trim();
        if let Some(rest) = t.strip_prefix('*') {
            toks.push((k + 1, "*"));
            ids.push((k + 1, rest.trim().to_owned()));
            continue;
        }
        toks.extend(t.split_whitespace().map(|w| (k + 1, w)));
    }
    let last_line = all.len().max(1);
    let mut tk = Tokens {
        src,
        toks,
        at: 0,
        last_line,
    };
    let mut obstacles = Vec::new();
    let mut object = 0;
    loop {
        let (line, marker) = tk.next("an object (`*`) or the end marker (`.`)")?;
        match marker {
            "." => break,
            "*" => {}
            other => {
                return Err(tk.err(
                    line,
                    format!("unknown marker \"{other}\" (expected `*` or `.`)"),
                ));
            }
        }
        let id = ids[object].1.clone();
        object += 1;
        if id.is_empty() {
            return Err(tk.err(line, "the object has no id after `*`"));
        }
        let object_pose = if newer {
            tk.pose("object pose")?
        } else {
            Pose::IDENTITY
        };
        let n = tk.count("number of shapes", MAX_SHAPES)?;
        if obstacles.len() + n > MAX_SHAPES {
            return Err(tk.err(line, format!("more than {MAX_SHAPES} shapes")));
        }
        for k in 0..n {
            let (sl, kind) = tk.next("a shape type")?;
            let shape = match kind {
                "box" => SceneShape::Box([
                    tk.positive("box x")?,
                    tk.positive("box y")?,
                    tk.positive("box z")?,
                ]),
                "sphere" => SceneShape::Sphere(tk.positive("sphere radius")?),
                "cylinder" => SceneShape::Cylinder(
                    tk.positive("cylinder radius")?,
                    tk.positive("cylinder length")?,
                ),
                "mesh" => {
                    let nv = tk.count("mesh vertex count", MAX_MESH_VERTICES)?;
                    let nt = tk.count("mesh triangle count", 2 * MAX_MESH_VERTICES)?;
                    let mut v = Vec::with_capacity(nv);
                    for _ in 0..nv {
                        v.push([
                            tk.num("vertex x")?,
                            tk.num("vertex y")?,
                            tk.num("vertex z")?,
                        ]);
                    }
                    let mut t = Vec::with_capacity(nt);
                    for _ in 0..nt {
                        let mut tri = [0u32; 3];
                        for c in &mut tri {
                            let (il, i) = tk.next("a triangle index")?;
                            *c = match i.parse::<u32>() {
                                Ok(x) if (x as usize) < nv => x,
                                _ => {
                                    return Err(tk.err(
                                        il,
                                        format!(
                                            "triangle index \"{i}\" is not one of the {nv} vertices"
                                        ),
                                    ));
                                }
                            };
                        }
                        t.push(tri);
                    }
                    if nv < 4 || nt == 0 {
                        return Err(tk.err(sl, format!("the mesh of \"{id}\" is empty or flat ({nv} vertices, {nt} triangles)")));
                    }
                    SceneShape::Mesh(v, t)
                }
                "cone" | "plane" => {
                    return Err(tk.err(
                        sl,
                        format!("shape \"{kind}\" of \"{id}\" has no obstacle equivalent (box, sphere, cylinder, mesh)"),
                    ));
                }
                other => {
                    return Err(tk.err(sl, format!("unknown shape \"{other}\" of \"{id}\"")));
                }
            };
            let pose = tk.pose("shape pose")?;
            for c in ["colour r", "colour g", "colour b", "colour a"] {
                tk.num(c)?;
            }
            obstacles.push(SceneObstacle {
                id: if n == 1 {
                    id.clone()
                } else {
                    format!("{id}#{k}")
                },
                shape,
                pose: object_pose.mul(&pose),
            });
        }
        if newer {
            let m = tk.count("number of subframes", MAX_SHAPES)?;
            for _ in 0..m {
                tk.next("a subframe name")?;
                tk.pose("subframe pose")?;
            }
        }
    }
    Ok(MoveitScene { name, obstacles })
}

#[cfg(test)]
mod tests {
    use super::*;
    use physv2a_core::math::Vec3;

    const NEWER: &str = "bench scene
* shelf
0.5 0 0
0 0 0 1
2
box
0.4 0.3 0.02
0 0 0.2
0 0 0 1
0.5 0.5 0.5 1
cylinder
0.02 0.4
0.1 0 0
0 0 0.7071067811865476 0.7071067811865476
0 0 0 0
1
tip
0 0 0.1
0 0 0 1
* ball
0 0.3 0.1
0 0 0 1
1
sphere
0.05
0 0 0
0 0 0 1
1 0 0 1
0
.
";

    const OLDER: &str = "old scene
* tetra
1
mesh
4 4
0 0 0
0.1 0 0
0 0.1 0
0 0 0.1
0 1 2
0 1 3
0 2 3
1 2 3
0.3 0 0.1
0 0 0 1
0 0 0 0
.
";

    #[test]
    fn reads_both_variants() {
        let s = parse_moveit_scene(NEWER, "a.scene").unwrap();
        assert_eq!(s.name, "bench scene");
        let ids: Vec<&str> = s.obstacles.iter().map(|o| o.id.as_str()).collect();
        assert_eq!(ids, ["shelf#0", "shelf#1", "ball"]);
        // The object pose composes with the shape pose.
        assert!((s.obstacles[0].pose.pos - Vec3::new(0.5, 0.0, 0.2)).norm() < 1e-12);
        assert!((s.obstacles[1].pose.pos - Vec3::new(0.6, 0.0, 0.0)).norm() < 1e-12);
        assert_eq!(s.obstacles[1].shape, SceneShape::Cylinder(0.02, 0.4));
        assert_eq!(s.obstacles[2].shape, SceneShape::Sphere(0.05));
        let o = parse_moveit_scene(OLDER, "b.scene").unwrap();
        assert_eq!(o.obstacles.len(), 1);
        assert_eq!(o.obstacles[0].id, "tetra");
        assert!(
            matches!(&o.obstacles[0].shape, SceneShape::Mesh(v, t) if v.len() == 4 && t.len() == 4)
        );
        assert!((o.obstacles[0].pose.pos - Vec3::new(0.3, 0.0, 0.1)).norm() < 1e-12);
    }

    #[test]
    fn errors_name_the_line() {
        let cone = NEWER.replace("sphere\n0.05", "cone\n0.05 0.1");
        let e = parse_moveit_scene(&cone, "c.scene")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 24") && e.contains("cone"), "{e}");
        let short = NEWER.replace("0.4 0.3 0.02", "0.4 0.3");
        let e = parse_moveit_scene(&short, "c.scene")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 8") && e.contains("box z"), "{e}");
        let unknown = NEWER.replace("box\n", "torus\n");
        let e = parse_moveit_scene(&unknown, "c.scene")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 6") && e.contains("torus"), "{e}");
        let truncated = &OLDER[..OLDER.len() - 3];
        let e = parse_moveit_scene(truncated, "c.scene")
            .unwrap_err()
            .to_string();
        assert!(e.contains("ends"), "{e}");
        let nan = OLDER.replace("0.3 0 0.1", "0.3 nan 0.1");
        let e = parse_moveit_scene(&nan, "c.scene").unwrap_err().to_string();
        assert!(e.contains("line 14"), "{e}");
        let idx = OLDER.replace("1 2 3\n0.3", "1 2 9\n0.3");
        let e = parse_moveit_scene(&idx, "c.scene").unwrap_err().to_string();
        assert!(e.contains("line 13") && e.contains("\"9\""), "{e}");
    }
}

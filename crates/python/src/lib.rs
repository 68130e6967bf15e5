//! `physv2a._physv2a`: the extension module under the Python package `physv2a`
//! (python/physv2a/__init__.py wraps it; docs/python.md).
//!
//! Everything crosses the boundary as text (JSON documents: scenes, settings, traces, masks),
//! numbers, lists and bytes (Parquet tables), so the Python side sees exactly the command
//! line's contracts: `plan` is `run --json`, `screen` is `physv2a screen`'s table. The GIL is
//! released around every planning call. Errors are `BadInput` (a `ValueError`) when the input
//! was at fault, with the command line's message (file and field), else `PhysV2AError`.

#![allow(unsafe_code)]
// pyo3's macros expand to FFI glue.
// pyo3 extracts every Python argument into an owned value (a `Vec<f64>`, a `PathBuf`).
#![allow(clippy::needless_pass_by_value)]

use std::path::PathBuf;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use physv2a_core::plan::{Method, Settings};
use physv2a_core::robot::collision::{CollisionSetup, GeometryModel, MeshSearch};
use physv2a_core::robot::{self, Data, IkOptions, Model, TipChoice};
use physv2a_core::scene::Scene;
use physv2a_core::screen::{self, ScreenInput, Shard};
use physv2a_core::smask::{self, MaskFile};

pyo3::create_exception!(
    _physv2a,
    PhysV2AError,
    PyRuntimeError,
    "A physv2a failure that is not the input's fault."
);
pyo3::create_exception!(
    _physv2a,
    BadInput,
    PyValueError,
    "Bad input: the message names the file (or argument) and the field, as the command line's exit-2 errors do."
);

fn py_err(e: &physv2a_core::Error) -> PyErr {
    if e.is_bad_input() {
        BadInput::new_err(e.to_string())
    } else {
        PhysV2AError::new_err(e.to_string())
    }
}

fn bad(field: &str, msg: impl std::fmt::Display) -> PyErr {
    BadInput::new_err(format!("{field}: {msg}"))
}

fn json_err(e: &serde_json::Error) -> PyErr {
    PhysV2AError::new_err(format!("encoding JSON: {e}"))
}

fn method(m: &str) -> PyResult<Method> {
    Method::parse(m).ok_or_else(|| {
        bad(
            "method",
            format!("\"{m}\" is not one of m0, m1, m2, m3, no-smask"),
        )
    })
}

/// Settings from JSON text (`None`: the defaults); deprecation warnings are returned.
fn settings(text: Option<&str>, src: &str) -> PyResult<(Settings, Vec<String>)> {
    match text {
        Some(t) => Settings::parse_with_warnings(t, src).map_err(|e| py_err(&e)),
        None => Ok((Settings::default(), Vec::new())),
    }
}

fn warn(py: Python<'_>, msgs: &[String]) -> PyResult<()> {
    for m in msgs {
        let c = std::ffi::CString::new(m.replace('\0', " ")).unwrap_or_default();
        PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &c, 2)?;
    }
    Ok(())
}

fn search() -> MeshSearch {
    MeshSearch::from_env()
}

/// A scene from its JSON text (named `src` in errors).
fn scene(text: &str, src: &str) -> PyResult<Scene> {
    Scene::parse(text, src).map_err(|e| py_err(&e))
}

/// Settings values whose planning contexts are kept between `plan` calls, at most.
const CACHED_SETTINGS: usize = 8;

/// The planning contexts (robot model, geometry, QGMM prior, workspace shell, home) kept
/// between `plan` calls, one set per settings value (the most recent [`CACHED_SETTINGS`]):
/// a second scene with the same robot and settings does not rebuild them, as `screen` does
/// not within a batch.
fn contexts(settings: &Settings) -> std::sync::Arc<screen::Contexts> {
    static CACHE: std::sync::Mutex<Vec<(String, std::sync::Arc<screen::Contexts>)>> =
        std::sync::Mutex::new(Vec::new());
    let key = screen::settings_sha256(settings);
    let mut c = CACHE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(i) = c.iter().position(|(k, _)| *k == key) {
        let hit = c.remove(i);
        let ctx = std::sync::Arc::clone(&hit.1);
        c.push(hit);
        return ctx;
    }
    if c.len() >= CACHED_SETTINGS {
        c.remove(0);
    }
    let ctx = std::sync::Arc::new(screen::Contexts::default());
    c.push((key, std::sync::Arc::clone(&ctx)));
    ctx
}

/// The version of the Rust core (the command line's `physv2a --version`).
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

/// Validates scene JSON text; returns a JSON summary `{id, frames, grasps, duration_s,
/// robot, warnings}`.
#[pyfunction]
#[pyo3(signature = (text, src, base_dir))]
fn scene_check(py: Python<'_>, text: &str, src: &str, base_dir: PathBuf) -> PyResult<String> {
    py.detach(|| {
        let s = scene(text, src)?;
        let model = s.robot_model(&base_dir, src).map_err(|e| py_err(&e))?;
        serde_json::to_string(&serde_json::json!({
            "id": s.id,
            "frames": s.frames(),
            "grasps": s.grasps.len(),
            "duration_s": s.times[s.times.len() - 1] - s.times[0],
            "robot": model.origin,
            "warnings": s.warnings,
        }))
        .map_err(|e| json_err(&e))
    })
}

/// A synthetic task's scene (`scene synth`) as JSON text.
#[pyfunction]
#[pyo3(signature = (task, seed=0, robot="rm75", fps=None))]
fn scene_synth(task: &str, seed: u64, robot: &str, fps: Option<f64>) -> PyResult<String> {
    use physv2a_core::scene::synth;
    let frame_dt_s = match fps {
        Some(f) if f.is_finite() && f > 0.0 && f <= 1000.0 => 1.0 / f,
        Some(f) => return Err(bad("fps", format!("{f} is not in (0, 1000]"))),
        None => synth::DEFAULT_FRAME_DT_S,
    };
    let r = if robot == "rm75" {
        synth::SynthRobot::rm75()
    } else {
        let spec = robot::Robot::resolve(robot).map_err(|e| py_err(&e))?;
        let model = spec.build(&TipChoice::Default).map_err(|e| py_err(&e))?;
        let file = robot_override(robot)?;
        synth::SynthRobot {
            file,
            scale: physv2a_core::eval::placement_scale(&model).map_err(|e| py_err(&e))?,
        }
    };
    let opts = synth::SynthOptions {
        frame_dt_s,
        ..Default::default()
    };
    let f = synth::generate_with(task, seed, &r, &opts).ok_or_else(|| {
        bad(
            "task",
            format!("\"{task}\" is not one of {}", synth::TASKS.join(", ")),
        )
    })?;
    serde_json::to_string(&f).map_err(|e| json_err(&e))
}

/// Plans a scene (JSON text; relative paths resolve against `base_dir`) with `method` and
/// optional settings JSON; returns `run --json`'s document as JSON text.
#[pyfunction]
#[pyo3(signature = (text, src, base_dir, settings_json=None, method_id="m3", why_not=false))]
fn plan_json(
    py: Python<'_>,
    text: &str,
    src: &str,
    base_dir: PathBuf,
    settings_json: Option<&str>,
    method_id: &str,
    why_not: bool,
) -> PyResult<String> {
    let m = method(method_id)?;
    let (mut s, warnings) = settings(settings_json, "settings")?;
    warn(py, &warnings)?;
    if why_not {
        s.all_stages = true;
    }
    py.detach(|| {
        let sc = scene(text, src)?;
        let search = search();
        let ctx = contexts(&s)
            .get(&sc, &base_dir, src, &s, "settings", &search)
            .map_err(|e| py_err(&e))?;
        let trace = ctx.run(&sc, &s, m, None).map_err(|e| py_err(&e))?;
        serde_json::to_string(&physv2a_core::plan::summary::run_json(&trace, why_not))
            .map_err(|e| json_err(&e))
    })
}

/// Screens scene files (`physv2a screen`): returns the results table and, with
/// `candidates`, the candidates table, as Parquet bytes with the command's columns and
/// metadata. `indices` gives each path's position in the full list (default 0, 1, …);
/// `expand` lists directories and globs as the command does.
#[pyfunction]
#[pyo3(signature = (paths, indices=None, robot=None, settings_json=None, method_id="m2", candidates=false, expand=true))]
#[allow(clippy::type_complexity)]
fn screen_parquet<'py>(
    py: Python<'py>,
    paths: Vec<String>,
    indices: Option<Vec<u64>>,
    robot: Option<String>,
    settings_json: Option<&str>,
    method_id: &str,
    candidates: bool,
    expand: bool,
) -> PyResult<(Bound<'py, PyBytes>, Option<Bound<'py, PyBytes>>)> {
    let m = method(method_id)?;
    let (s, warnings) = settings(settings_json, "settings")?;
    warn(py, &warnings)?;
    let (rows, cands) = py.detach(|| -> PyResult<(Vec<u8>, Option<Vec<u8>>)> {
        let files: Vec<PathBuf> = if expand {
            screen::expand_inputs(&paths, "json").map_err(|e| py_err(&e))?
        } else {
            paths.iter().map(PathBuf::from).collect()
        };
        let idx: Vec<u64> = match &indices {
            Some(i) if i.len() == files.len() => i.clone(),
            Some(i) => {
                return Err(bad(
                    "indices",
                    format!("{} indices for {} scenes", i.len(), files.len()),
                ));
            }
            None => (0..files.len() as u64).collect(),
        };
        let robot_file = robot.as_deref().map(robot_override).transpose()?;
        let inputs: Vec<ScreenInput> = files
            .into_iter()
            .zip(idx)
            .map(|(path, index)| ScreenInput { index, path })
            .collect();
        let search = search();
        let cfg = screen::ScreenConfig {
            settings: &s,
            settings_src: "settings",
            method: m,
            robot: robot_file.clone(),
            mesh_search: &search,
        };
        let contexts = screen::Contexts::default();
        let done = screen::screen(&inputs, &cfg, &contexts, candidates, &|_| {});
        let meta =
            |kind: &str| screen::table_metadata(kind, &s, m, robot_file.as_ref(), Shard::ALL);
        let rows: Vec<_> = done.iter().map(|d| d.0.clone()).collect();
        let r =
            physv2a_interop::table::to_parquet(&rows, &meta("results")).map_err(|e| py_err(&e))?;
        let c = if candidates {
            let cs: Vec<_> = done.iter().flat_map(|d| d.1.iter().cloned()).collect();
            Some(
                physv2a_interop::table::to_parquet(&cs, &meta("candidates"))
                    .map_err(|e| py_err(&e))?,
            )
        } else {
            None
        };
        Ok((r, c))
    })?;
    Ok((PyBytes::new(py, &rows), cands.map(|c| PyBytes::new(py, &c))))
}

fn robot_override(r: &str) -> PyResult<physv2a_core::scene::RobotFile> {
    physv2a_core::scene::RobotFile::from_arg(r, "robot").map_err(|e| py_err(&e))
}

/// An S-Mask for a scene (`smask suggest`): `heuristic`, `vlm` (the OpenAI-compatible
/// endpoint of the settings' `smask.vlm`), or `labels` (a mask file, projected and
/// validated); returns the validated mask file as JSON text.
#[pyfunction]
#[pyo3(signature = (text, src, base_dir, provider="heuristic", labels=None, settings_json=None))]
fn smask_suggest_json(
    py: Python<'_>,
    text: &str,
    src: &str,
    base_dir: PathBuf,
    provider: &str,
    labels: Option<PathBuf>,
    settings_json: Option<&str>,
) -> PyResult<String> {
    let (s, warnings) = settings(settings_json, "settings")?;
    warn(py, &warnings)?;
    py.detach(|| {
        let sc = scene(text, src)?;
        let mask: MaskFile = match (provider, &labels) {
            ("heuristic", None) => smask::suggest_heuristic(&sc),
            ("vlm", None) => physv2a_vlm::suggest_vlm(&sc, src, &base_dir, &s, 0),
            ("labels", Some(p)) => MaskFile::load(p)
                .and_then(|l| smask::from_labels(&sc, &l, &p.display().to_string())),
            ("labels", None) => return Err(bad("labels", "provider labels needs a labels file")),
            (_, Some(_)) => return Err(bad("labels", "only provider labels takes a labels file")),
            (other, None) => {
                return Err(bad(
                    "provider",
                    format!("\"{other}\" is not heuristic, vlm or labels"),
                ));
            }
        }
        .map_err(|e| py_err(&e))?;
        serde_json::to_string(&mask).map_err(|e| json_err(&e))
    })
}

/// A robot: its kinematic chain and collision geometry (`physv2a robot …`).
#[pyclass(frozen, module = "physv2a._physv2a")]
struct RobotCore {
    model: Model,
    geometry: GeometryModel,
}

impl RobotCore {
    fn q(&self, q: &[f64], field: &str) -> PyResult<()> {
        let n = self.model.dof();
        if q.len() != n {
            return Err(bad(
                field,
                format!(
                    "{} values, expected {n} (one per joint: {})",
                    q.len(),
                    self.model.joint_names().join(", ")
                ),
            ));
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(bad(
                &format!("{field}[{i}]"),
                format!("{} is not finite", q[i]),
            ));
        }
        Ok(())
    }
}

#[pymethods]
impl RobotCore {
    /// `name_or_urdf`: a shipped robot (`rm75`, `panda`) or a URDF file; `tip`: the tip link
    /// (default the robot's).
    #[new]
    #[pyo3(signature = (name_or_urdf, tip=None))]
    fn new(name_or_urdf: &str, tip: Option<&str>) -> PyResult<Self> {
        let spec = robot::Robot::resolve(name_or_urdf)
            .map_err(|e| py_err(&e))?
            .with_tool(tip, None);
        let model = spec.build(&TipChoice::Default).map_err(|e| py_err(&e))?;
        let geometry = spec.geometry(&model, &search()).map_err(|e| py_err(&e))?;
        Ok(Self { model, geometry })
    }

    /// Chain joint names, in order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .joint_names()
            .iter()
            .map(|s| (*s).to_owned())
            .collect()
    }

    /// The tip link.
    #[getter]
    fn tip(&self) -> String {
        self.model.tip_link.clone()
    }

    /// Lower and upper position limits.
    #[getter]
    fn limits(&self) -> (Vec<f64>, Vec<f64>) {
        (
            self.model.joints.iter().map(|j| j.lower).collect(),
            self.model.joints.iter().map(|j| j.upper).collect(),
        )
    }

    /// The TCP pose (4 × 4 rows, base frame) at `q`.
    fn fk(&self, q: Vec<f64>) -> PyResult<[[f64; 4]; 4]> {
        self.q(&q, "q")?;
        let mut data = Data::new(&self.model);
        Ok(robot::fk(&self.model, &mut data, &q).to_rows())
    }

    /// The geometric Jacobian (6 × n, base axes, translational rows first) at `q`.
    fn jacobian(&self, q: Vec<f64>) -> PyResult<Vec<Vec<f64>>> {
        self.q(&q, "q")?;
        let mut data = Data::new(&self.model);
        robot::jacobian(&self.model, &mut data, &q);
        Ok(data.jacobian_rows().iter().map(|r| r.to_vec()).collect())
    }

    /// IK of a pose `[x, y, z, qx, qy, qz, qw]` or a row-major 4 × 4 matrix (16 values); returns JSON `{q, converged, pos_err,
    /// rot_err, iterations, attempts}` (`robot ik --json`).
    #[pyo3(signature = (pose, seed_q=None, restarts=8, seed=0))]
    fn ik(
        &self,
        py: Python<'_>,
        pose: Vec<f64>,
        seed_q: Option<Vec<f64>>,
        restarts: usize,
        seed: u64,
    ) -> PyResult<String> {
        if pose.iter().any(|v| !v.is_finite()) {
            return Err(bad("pose", "not finite"));
        }
        let target = match pose.len() {
            7 => {
                let qn = physv2a_core::math::quat::norm([pose[3], pose[4], pose[5], pose[6]]);
                if (qn - 1.0).abs() > 1e-3 {
                    return Err(bad(
                        "pose",
                        format!("quaternion norm {qn:.6} is not 1 (tolerance 1e-3)"),
                    ));
                }
                physv2a_core::math::Pose::from_pos_quat(
                    [pose[0], pose[1], pose[2]],
                    [pose[3], pose[4], pose[5], pose[6]],
                )
            }
            16 => {
                let r = physv2a_core::math::Mat3::new(
                    pose[0], pose[1], pose[2], pose[4], pose[5], pose[6], pose[8], pose[9],
                    pose[10],
                );
                let ortho = (r.transpose() * r - physv2a_core::math::Mat3::identity()).norm();
                if ortho > 1e-4 || r.determinant() < 0.0 || pose[12..16] != [0.0, 0.0, 0.0, 1.0] {
                    return Err(bad(
                        "pose",
                        "the 4 × 4 matrix is not a rigid transform (orthonormal rotation, det +1, bottom row 0 0 0 1)",
                    ));
                }
                physv2a_core::math::Pose::new(
                    physv2a_core::math::quat::to_rotation(physv2a_core::math::quat::from_rotation(
                        &r,
                    )),
                    physv2a_core::math::Vec3::new(pose[3], pose[7], pose[11]),
                )
            }
            n => {
                return Err(bad(
                    "pose",
                    format!("{n} values: expected x, y, z, qx, qy, qz, qw or a 4 × 4 matrix"),
                ));
            }
        };
        let seed_q = match seed_q {
            Some(s) => {
                self.q(&s, "seed_q")?;
                s
            }
            None => self.model.mid_configuration(),
        };
        let opts = IkOptions {
            restarts,
            seed,
            ..IkOptions::default()
        };
        let sol = py.detach(|| {
            let mut data = Data::new(&self.model);
            robot::solve(&self.model, &mut data, &target, &seed_q, &opts)
        });
        serde_json::to_string(&sol.report_json()).map_err(|e| json_err(&e))
    }

    /// Every checked pair's signed distance at `q` against each other and the table at
    /// `table_z`; JSON `[{a, b, separation: {distance, point_a, point_b}}]`, closest first
    /// (`robot collide --json`'s `pairs`).
    #[pyo3(signature = (q, table_z=0.0))]
    fn collide(&self, q: Vec<f64>, table_z: f64) -> PyResult<String> {
        self.q(&q, "q")?;
        if !table_z.is_finite() {
            return Err(bad("table_z", "not finite"));
        }
        let allowed = self.geometry.allowed_collisions();
        let setup = CollisionSetup::new(
            &self.model,
            &self.geometry,
            allowed.checked_links(),
            table_z,
            0.0,
            0.0,
        );
        let d = robot::collision::all_distances(&self.model, &self.geometry, &setup, &q);
        serde_json::to_string(&d).map_err(|e| json_err(&e))
    }
}

/// The module.
#[pymodule]
fn _physv2a(m: &Bound<'_, PyModule>) -> PyResult<()> {
    physv2a_interop::formats::install();
    m.add("PhysV2AError", m.py().get_type::<PhysV2AError>())?;
    m.add("BadInput", m.py().get_type::<BadInput>())?;
    m.add_class::<RobotCore>()?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(scene_check, m)?)?;
    m.add_function(wrap_pyfunction!(scene_synth, m)?)?;
    m.add_function(wrap_pyfunction!(plan_json, m)?)?;
    m.add_function(wrap_pyfunction!(screen_parquet, m)?)?;
    m.add_function(wrap_pyfunction!(smask_suggest_json, m)?)?;
    Ok(())
}

//! `physv2a robot info|fk|jacobian|ik`.

use anyhow::Result;
use clap::{Args, Subcommand};
use serde_json::json;

use super::args::{parse_n, parse_pose};
use physv2a_core::robot::collision::{GeometryModel, MeshSearch};
use physv2a_core::robot::{self, Data, IkOptions, Model, TipChoice};

#[derive(Subcommand, Debug)]
pub(crate) enum RobotCmd {
    /// Joint names, types, limits, velocities, tip link, TCP offset, FK at zero.
    Info {
        #[command(flatten)]
        robot: RobotArg,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Forward kinematics of the TCP (or `--tip LINK`).
    Fk {
        #[command(flatten)]
        robot: RobotArg,
        /// Joint values q1,..,qn (rad / m), one per chain joint.
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Inverse dynamics (RNEA): the joint torques that produce `ddq` at `(q, dq)` under
    /// gravity (−9.81 m/s² along the base's z), with an optional point-mass payload at the TCP.
    Torque {
        #[command(flatten)]
        robot: RobotArg,
        /// Joint values q1,..,qn (rad / m).
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Joint velocities (rad/s, m/s); default 0.
        #[arg(long, allow_hyphen_values = true)]
        dq: Option<String>,
        /// Joint accelerations (rad/s², m/s²); default 0.
        #[arg(long, allow_hyphen_values = true)]
        ddq: Option<String>,
        /// A point mass held at the TCP (kg, in [0, 1000]).
        #[arg(long, value_name = "M", allow_hyphen_values = true)]
        payload_kg: Option<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Geometric Jacobian (6 × n, base axes, translational rows first).
    Jacobian {
        #[command(flatten)]
        robot: RobotArg,
        /// Joint values q1,..,qn.
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Collision distances at one configuration: every enabled pair (closest first) and every
    /// moving body's height above the table.
    Collide {
        #[command(flatten)]
        robot: RobotArg,
        /// Joint values q1,..,qn.
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Table plane height (m).
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        table_z: f64,
        /// Also the obstacles of this scene file (pairs `b` = `obstacle:<id>`).
        #[arg(long)]
        scene: Option<std::path::PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Inverse kinematics for one pose (tight tolerance 1e-5 m / 1e-4 rad).
    Ik {
        #[command(flatten)]
        robot: RobotArg,
        /// Target pose x,y,z,qx,qy,qz,qw in the base frame.
        #[arg(long, allow_hyphen_values = true)]
        pose: String,
        /// Seed configuration (default: the middle of the joint limits).
        #[arg(long, allow_hyphen_values = true)]
        seed_q: Option<String>,
        /// Random restarts after the seeded attempt.
        #[arg(long, default_value_t = IkOptions::default().restarts)]
        restarts: usize,
        /// Seed of the restart generator.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Iteration cap per attempt.
        #[arg(long, default_value_t = IkOptions::default().max_iters)]
        max_iters: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Args, Debug)]
pub(crate) struct RobotArg {
    /// Shipped robot name (rm75, panda) or URDF path.
    robot: String,
    #[command(flatten)]
    tool: super::tool::ToolArgs,
    /// Drop the TCP offset of the default tip.
    #[arg(long, conflicts_with = "tcp_offset")]
    no_tcp: bool,
}

impl RobotArg {
    fn tip(&self) -> TipChoice {
        if self.no_tcp {
            TipChoice::DefaultNoTcp
        } else {
            TipChoice::Default
        }
    }

    /// The kinematic chain (no geometry: FK and IK need no meshes).
    fn model(&self) -> Result<Model> {
        Ok(self.tool.spec(&self.robot)?.build(&self.tip())?)
    }

    /// The chain and its collision geometry, meshes found through `search`.
    fn with_geometry(&self, search: &MeshSearch) -> Result<(Model, GeometryModel)> {
        let spec = self.tool.spec(&self.robot)?;
        let model = spec.build(&self.tip())?;
        let geometry = spec.geometry(&model, search)?;
        Ok((model, geometry))
    }
}

fn q_arg(model: &Model, s: &str) -> Result<Vec<f64>> {
    parse_n(
        "--q",
        s,
        model.dof(),
        &format!("one per joint: {}", model.joint_names().join(", ")),
    )
}

fn print_json(v: &serde_json::Value) -> Result<()> {
    println!("{}", serde_json::to_string(v)?);
    Ok(())
}

fn fmt_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.6}")).collect();
    format!("[{}]", parts.join(", "))
}

pub(crate) fn run(cmd: RobotCmd, search: &MeshSearch) -> Result<()> {
    match cmd {
        RobotCmd::Info { robot: r, json } => {
            let (model, geometry) = r.with_geometry(search)?;
            info(&model, &geometry, json)
        }
        RobotCmd::Collide {
            robot: r,
            q,
            table_z,
            scene,
            json,
        } => {
            let (model, geometry) = r.with_geometry(search)?;
            let obstacles = match scene {
                Some(p) => {
                    let sc = physv2a_core::scene::Scene::load(&p)?;
                    let mut all = sc.obstacles.clone();
                    if !sc.clouds.is_empty() {
                        // Point clouds as a run filters them: the robot's own points at the
                        // default settings' home, the table's at the table height given here.
                        let s = physv2a_core::plan::Settings::default();
                        let home = s.ik.home.resolve(&model, &geometry, table_z, "settings")?;
                        let g = std::sync::Arc::new(geometry.clone());
                        all.extend(
                            physv2a_core::plan::cloud::cloud_obstacles(
                                &sc, &model, &g, &home, table_z, &s,
                            )
                            .iter()
                            .cloned(),
                        );
                    }
                    all
                }
                None => Vec::new(),
            };
            collide(&model, &geometry, &q, table_z, obstacles, json)
        }
        RobotCmd::Torque {
            robot: r,
            q,
            dq,
            ddq,
            payload_kg,
            json,
        } => {
            let model = r.model()?;
            let n = model.dof();
            let q = q_arg(&model, &q)?;
            let per = format!("one per joint: {}", model.joint_names().join(", "));
            let dq = match dq {
                Some(s) => parse_n("--dq", &s, n, &per)?,
                None => vec![0.0; n],
            };
            let ddq = match ddq {
                Some(s) => parse_n("--ddq", &s, n, &per)?,
                None => vec![0.0; n],
            };
            let payload = match payload_kg {
                Some(m) if !(m.is_finite() && (0.0..=1000.0).contains(&m)) => {
                    return Err(super::common::bad(format!(
                        "--payload-kg: {m} is not a mass in [0, 1000] kg"
                    )));
                }
                Some(m) => Some(robot::dynamics::Payload {
                    mass: m,
                    ..Default::default()
                }),
                None => None,
            };
            let mut data = Data::new(&model);
            let mut tau = vec![0.0; n];
            robot::dynamics::rnea(&model, &mut data, &q, &dq, &ddq, payload.as_ref(), &mut tau);
            if json {
                print_json(&json!({
                    "joint_names": model.joint_names(),
                    "q": q,
                    "dq": dq,
                    "ddq": ddq,
                    "payload_kg": payload_kg.unwrap_or(0.0),
                    "gravity": [0.0, 0.0, -robot::dynamics::GRAVITY],
                    "tau": tau,
                }))
            } else {
                for (name, t) in model.joint_names().iter().zip(&tau) {
                    println!("{name:<16} {t:>12.6} N·m");
                }
                Ok(())
            }
        }
        RobotCmd::Fk { robot: r, q, json } => {
            let model = r.model()?;
            let q = q_arg(&model, &q)?;
            let mut data = Data::new(&model);
            let t = *robot::fk(&model, &mut data, &q);
            let v = json!({
                "tip": model.tip_link,
                "tcp_offset_applied": model.has_tcp,
                "joint_names": model.joint_names(),
                "q": q,
                "position": [t.pos.x, t.pos.y, t.pos.z],
                "quaternion_xyzw": t.quaternion_xyzw(),
                "matrix": t.to_rows(),
            });
            if json {
                print_json(&v)
            } else {
                println!(
                    "tip {} (TCP offset {})",
                    model.tip_link,
                    if model.has_tcp {
                        "applied"
                    } else {
                        "not applied"
                    }
                );
                println!("position        {}", fmt_vec(t.pos.as_slice()));
                println!("quaternion xyzw {}", fmt_vec(&t.quaternion_xyzw()));
                Ok(())
            }
        }
        RobotCmd::Jacobian { robot: r, q, json } => {
            let model = r.model()?;
            let q = q_arg(&model, &q)?;
            let mut data = Data::new(&model);
            robot::jacobian(&model, &mut data, &q);
            let rows = data.jacobian_rows();
            let c = robot::conditioning(&data, robot::L0_DEFAULT);
            if json {
                print_json(&json!({
                    "tip": model.tip_link,
                    "joint_names": model.joint_names(),
                    "jacobian": rows,
                    "sigma_min_scaled": c.sigma_min,
                    "kappa_scaled": if c.kappa.is_finite() { json!(c.kappa) } else { json!(null) },
                }))
            } else {
                println!(
                    "Jacobian at {} (base axes; rows vx vy vz wx wy wz):",
                    model.tip_link
                );
                for (name, row) in ["vx", "vy", "vz", "wx", "wy", "wz"].iter().zip(&rows) {
                    println!("  {name} {}", fmt_vec(row));
                }
                println!(
                    "scaled (l0 = {} m): sigma_min {:.6}, kappa {:.3}",
                    robot::L0_DEFAULT,
                    c.sigma_min,
                    c.kappa
                );
                Ok(())
            }
        }
        RobotCmd::Ik {
            robot: r,
            pose,
            seed_q,
            restarts,
            seed,
            max_iters,
            json,
        } => {
            let model = r.model()?;
            let target = parse_pose("--pose", &pose)?;
            let seed_q = match seed_q {
                Some(s) => parse_n("--seed-q", &s, model.dof(), "one per joint")?,
                None => model.mid_configuration(),
            };
            let opts = IkOptions {
                restarts,
                seed,
                max_iters,
                ..IkOptions::default()
            };
            let mut data = Data::new(&model);
            let sol = robot::solve(&model, &mut data, &target, &seed_q, &opts);
            if json {
                let mut out = sol.report_json();
                out.insert("tip".into(), model.tip_link.clone().into());
                out.insert("joint_names".into(), model.joint_names().into());
                print_json(&serde_json::Value::Object(out))
            } else {
                println!(
                    "{} after {} iterations ({} attempts): pos_err {:.3e} m, rot_err {:.3e} rad",
                    if sol.report.converged {
                        "converged"
                    } else {
                        "NOT converged"
                    },
                    sol.report.iterations,
                    sol.report.attempts,
                    sol.report.pos_err,
                    sol.report.rot_err
                );
                println!("q {}", fmt_vec(&sol.q));
                Ok(())
            }
        }
    }
}

fn info(model: &Model, geometry: &GeometryModel, json: bool) -> Result<()> {
    for w in model.warnings.iter().chain(&geometry.warnings) {
        eprintln!("warning: {w}");
    }
    let mut data = Data::new(model);
    let zero = vec![0.0; model.dof()];
    let t = *robot::fk(model, &mut data, &zero);
    let joints: Vec<_> = model
        .joints
        .iter()
        .zip(&model.dynamic_limits)
        .map(|(j, l)| {
            json!({
                "name": j.name,
                "type": j.kind,
                "lower": j.lower,
                "upper": j.upper,
                "velocity": if j.velocity.is_finite() { json!(j.velocity) } else { json!(null) },
                "effort": l.effort.unwrap_or(j.effort),
                "acceleration": l.acceleration,
                "jerk": l.jerk,
                "axis": j.axis,
                "parent_link": j.parent_link,
                "child_link": j.child_link,
                "mimic": j.mimic,
            })
        })
        .collect();
    let allowed = geometry.allowed_collisions();
    // The TCP's axes in the base frame at q = 0 (grasps approach along +z, close along y).
    let axis = |i: usize| {
        let c = t.rot.column(i);
        [c[0], c[1], c[2]]
    };
    if json {
        return print_json(&json!({
            "name": model.name,
            "origin": model.origin,
            "dof": model.dof(),
            "root_link": model.root_link,
            "tip": model.tip_link,
            "tcp_offset_applied": model.has_tcp,
            "tcp_offset": {
                "position": [model.tcp_offset.pos.x, model.tcp_offset.pos.y, model.tcp_offset.pos.z],
                "quaternion_xyzw": model.tcp_offset.quaternion_xyzw(),
            },
            "joint_names": model.joint_names(),
            "joints": joints,
            "limits_source": model.limits_source,
            "links": model.links.iter().map(|l| &l.name).collect::<Vec<_>>(),
            "collision": {
                "bodies": geometry.bodies.iter().zip(geometry.labels()).map(|(b, label)| json!({
                    "label": label,
                    "link": b.link,
                    "geometry": b.geometry,
                    "origin": {
                        "position": [b.origin.pos.x, b.origin.pos.y, b.origin.pos.z],
                        "quaternion_xyzw": b.origin.quaternion_xyzw(),
                    },
                    "tool": b.tool,
                })).collect::<Vec<_>>(),
                "skipped_links": geometry.skipped,
                "disabled_pairs": allowed.disabled,
                "checked_pairs": allowed.checked,
                "samples": allowed.samples,
            },
            "fk_zero": {
                "position": [t.pos.x, t.pos.y, t.pos.z],
                "quaternion_xyzw": t.quaternion_xyzw(),
                "axes": {"x": axis(0), "y": axis(1), "z": axis(2)},
            },
            "off_chain_joints": model.off_chain,
        }));
    }
    println!(
        "{} ({}): {} joints, base {}, tip {}",
        model.name,
        model.origin,
        model.dof(),
        model.root_link,
        model.tip_link
    );
    if model.has_tcp {
        println!(
            "TCP offset: position {} quaternion {}",
            fmt_vec(model.tcp_offset.pos.as_slice()),
            fmt_vec(&model.tcp_offset.quaternion_xyzw())
        );
    }
    println!(
        "{:<18} {:<10} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "joint", "type", "lower", "upper", "vel", "acc", "jerk", "effort"
    );
    let opt = |v: Option<f64>| v.map_or("-".to_owned(), |x| format!("{x}"));
    for (j, l) in model.joints.iter().zip(&model.dynamic_limits) {
        println!(
            "{:<18} {:<10} {:>9.4} {:>9.4} {:>9.3} {:>9} {:>9} {:>9}",
            j.name,
            format!("{:?}", j.kind).to_lowercase(),
            j.lower,
            j.upper,
            j.velocity,
            opt(l.acceleration),
            opt(l.jerk),
            opt(l.effort)
        );
    }
    match &model.limits_source {
        Some(s) => println!("limits beyond the URDF: {s}"),
        None => println!(
            "limits beyond the URDF: none (acceleration and jerk not given: checks of them are \
             skipped; add <robot>.limits.json beside the URDF)"
        ),
    }
    println!("FK at q = 0: position {}", fmt_vec(t.pos.as_slice()));
    println!(
        "TCP axes at q = 0 (base frame; grasps approach along +z): x {} y {} z {}",
        fmt_vec(&axis(0)),
        fmt_vec(&axis(1)),
        fmt_vec(&axis(2))
    );
    if !model.off_chain.is_empty() {
        println!(
            "joints off the chain, held at 0 ({}):",
            model.off_chain.len()
        );
        for j in &model.off_chain {
            println!(
                "  {:<24} {:<10} {} → {}{}",
                j.name,
                j.kind,
                j.parent_link,
                j.child_link,
                if j.below_tip {
                    "  (below the tip: moves with it, not part of the chain)"
                } else {
                    ""
                }
            );
        }
    }
    println!("collision bodies ({}):", geometry.bodies.len());
    for (b, label) in geometry.bodies.iter().zip(geometry.labels()) {
        println!(
            "  {:<24} {}{} at {}",
            label,
            b.geometry.describe(),
            if b.tool { " (tool)" } else { "" },
            fmt_vec(b.origin.pos.as_slice())
        );
    }
    for l in &geometry.skipped {
        println!("  {l:<24} skipped (mesh missing)");
    }
    println!(
        "disabled pairs ({}; MoveIt's rules over {} seeded samples):",
        allowed.disabled.len(),
        allowed.samples
    );
    for d in &allowed.disabled {
        println!("  {:<20} {:<20} {}", d.a, d.b, d.reason.as_str());
    }
    println!("checked pairs ({}):", allowed.checked.len());
    for [a, b] in &allowed.checked {
        println!("  {a:<20} {b}");
    }
    Ok(())
}

fn collide(
    model: &Model,
    geometry: &GeometryModel,
    q: &str,
    table_z: f64,
    obstacles: Vec<physv2a_core::robot::collision::Obstacle>,
    json: bool,
) -> Result<()> {
    use physv2a_core::robot::collision::{CollisionSetup, all_distances};
    if !table_z.is_finite() {
        return Err(super::common::bad("--table-z: not finite"));
    }
    let q = q_arg(model, q)?;
    let allowed = geometry.allowed_collisions();
    let setup = CollisionSetup::new(model, geometry, allowed.checked_links(), table_z, 0.0, 0.0)
        .with_obstacles(obstacles, 0.0);
    let d = all_distances(model, geometry, &setup, &q);
    if json {
        let frames = physv2a_core::robot::collision::body_frames(model, geometry, &q);
        let bodies: Vec<_> = geometry
            .bodies
            .iter()
            .zip(geometry.labels())
            .zip(&frames)
            .map(|((b, label), f)| {
                json!({
                    "label": label,
                    "link": b.link,
                    "geometry": b.geometry,
                    "position": [f.pos.x, f.pos.y, f.pos.z],
                    "quaternion_xyzw": f.quaternion_xyzw(),
                })
            })
            .collect();
        return print_json(&json!({
            "q": q,
            "table_z": table_z,
            "pairs": d,
            "bodies": bodies,
        }));
    }
    println!("{:<24} {:<24} {:>12}", "a", "b", "distance (m)");
    for p in &d {
        println!("{:<24} {:<24} {:>12.6}", p.a, p.b, p.separation.distance);
    }
    Ok(())
}

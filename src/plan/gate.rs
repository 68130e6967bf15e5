//! The hierarchical reachability gate (Eq. 8–11): ordered hard stages, each a small unit with
//! its id, threshold and measured value. A rejection is data, not an error.

use std::time::Instant;

use super::settings::Settings;
use super::trace::{CandidateTrace, Features, StageId, StageResult, Verdict, pose_row};
use crate::math::{Pose, Vec3};
use crate::reach::Gmm;
use crate::robot::{self, Data, IkOptions, Model, SeqOptions};

/// The workspace-support shell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shell {
    /// Shoulder point (base frame): the origin of the second joint at q = 0 (the first for
    /// single-joint chains).
    pub shoulder: Vec3,
    /// Sampled maximum TCP distance from the shoulder (m).
    pub max_reach: f64,
}

impl Shell {
    /// Samples `samples` configurations (seeded) and takes the largest TCP distance from the
    /// shoulder.
    pub fn sample(model: &Model, samples: usize, seed: u64) -> Self {
        use rand::SeedableRng as _;
        let mut data = Data::new(model);
        let zero = vec![0.0; model.dof()];
        robot::fk(model, &mut data, &zero);
        let frames = robot::fk_all_links(model, &mut data, &zero);
        let j = usize::from(model.dof() > 1);
        let shoulder_link = &model.joints[j].child_link;
        let shoulder = model
            .links
            .iter()
            .zip(&frames)
            .find(|(l, _)| &l.name == shoulder_link)
            .map(|(_, f)| f.pos)
            .unwrap_or_else(Vec3::zeros);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_5e11);
        let mut q = vec![0.0; model.dof()];
        let mut max_reach: f64 = 0.0;
        for _ in 0..samples.max(1) {
            model.random_configuration(&mut rng, &mut q);
            let t = robot::fk(model, &mut data, &q);
            max_reach = max_reach.max((t.pos - shoulder).norm());
        }
        Self {
            shoulder,
            max_reach,
        }
    }
}

/// Everything a candidate evaluation reads (shared, immutable).
#[derive(Debug)]
pub struct GateContext<'a> {
    /// Robot.
    pub model: &'a Model,
    /// Reachability prior.
    pub gmm: &'a Gmm,
    /// τ.
    pub tau: f64,
    /// Settings.
    pub settings: &'a Settings,
    /// Workspace shell.
    pub shell: Shell,
    /// Table height (m).
    pub table_z: f64,
    /// Frame times (s).
    pub times: &'a [f64],
    /// Object trajectory.
    pub object: &'a [Pose],
    /// Home configuration for the start IK.
    pub home: Vec<f64>,
}

/// Time spent per stage (s) for one candidate.
#[derive(Clone, Debug, Default)]
pub struct StageClock {
    /// Seconds per stage id (`fuse` included).
    pub secs: std::collections::BTreeMap<&'static str, f64>,
}

impl StageClock {
    fn time<T>(&mut self, name: &'static str, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let r = f();
        *self.secs.entry(name).or_default() += t.elapsed().as_secs_f64();
        r
    }
}

fn stage_result(
    stage: StageId,
    passed: bool,
    value: f64,
    threshold: f64,
    frame: Option<usize>,
    quantity: &str,
) -> StageResult {
    StageResult {
        stage,
        passed,
        value,
        threshold,
        frame,
        quantity: quantity.into(),
    }
}

fn pass(
    stage: StageId,
    value: f64,
    threshold: f64,
    frame: Option<usize>,
    quantity: &str,
) -> StageResult {
    stage_result(stage, true, value, threshold, frame, quantity)
}

fn fail(
    stage: StageId,
    value: f64,
    threshold: f64,
    frame: Option<usize>,
    quantity: &str,
) -> StageResult {
    stage_result(stage, false, value, threshold, frame, quantity)
}

/// Workspace stage over the TCP trajectory.
pub fn workspace_stage(ctx: &GateContext<'_>, tcp: &[Pose]) -> StageResult {
    let ws = &ctx.settings.workspace;
    let max = ctx.shell.max_reach + ws.reach_margin_m;
    let mut worst = (f64::NEG_INFINITY, 0);
    for (t, p) in tcp.iter().enumerate() {
        if p.pos.z < ctx.table_z {
            return fail(
                StageId::Workspace,
                p.pos.z,
                ctx.table_z,
                Some(t),
                "TCP height z (m) >= table",
            );
        }
        let d = (p.pos - ctx.shell.shoulder).norm();
        if d > max {
            return fail(
                StageId::Workspace,
                d,
                max,
                Some(t),
                "distance from shoulder (m) <= max reach + margin",
            );
        }
        let r = p.pos.x.hypot(p.pos.y);
        if r < ws.base_cylinder_radius_m {
            return fail(
                StageId::Workspace,
                r,
                ws.base_cylinder_radius_m,
                Some(t),
                "distance from base axis (m) >= cylinder radius",
            );
        }
        if d - max > worst.0 {
            worst = (d - max, t);
        }
    }
    let d = (tcp[worst.1].pos - ctx.shell.shoulder).norm();
    pass(
        StageId::Workspace,
        d,
        max,
        Some(worst.1),
        "distance from shoulder (m) <= max reach + margin",
    )
}

/// QGMM stage; also returns the per-waypoint log-likelihoods.
pub fn qgmm_stage(ctx: &GateContext<'_>, tcp: &[Pose]) -> (StageResult, Vec<f64>) {
    let ll: Vec<f64> = tcp.iter().map(|p| ctx.gmm.log_likelihood_pose(p)).collect();
    let (worst_t, worst) =
        ll.iter().copied().enumerate().fold(
            (0, f64::INFINITY),
            |a, (t, v)| if v < a.1 { (t, v) } else { a },
        );
    let q = "QGMM log-likelihood >= tau";
    let r = match ll.iter().position(|&v| v < ctx.tau) {
        Some(t) => fail(StageId::Qgmm, ll[t], ctx.tau, Some(t), q),
        None => pass(StageId::Qgmm, worst, ctx.tau, Some(worst_t), q),
    };
    (r, ll)
}

fn ik_stage(
    stage: StageId,
    pos: f64,
    rot: f64,
    tol_p: f64,
    tol_r: f64,
    frame: usize,
) -> StageResult {
    if pos > tol_p {
        fail(
            stage,
            pos,
            tol_p,
            Some(frame),
            "IK position residual (m) <= tolerance",
        )
    } else if rot > tol_r {
        fail(
            stage,
            rot,
            tol_r,
            Some(frame),
            "IK rotation residual (rad) <= tolerance",
        )
    } else {
        pass(
            stage,
            pos,
            tol_p,
            Some(frame),
            "IK position residual (m) <= tolerance",
        )
    }
}

fn candidate_seed(settings: &Settings, id: usize) -> u64 {
    settings.seed
        ^ (id as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

fn wrapped_step(model: &Model, a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(&model.joints)
        .map(|((x, y), j)| {
            let d = if j.wraps() {
                crate::math::wrap_angle(y - x)
            } else {
                y - x
            };
            d * d
        })
        .sum::<f64>()
        .sqrt()
}

/// Evaluates one candidate through the gate. With `all_stages`, every stage runs even after a
/// failure (IK then continues with best-effort solutions); otherwise the candidate stops at its
/// first failed stage (the paper's hierarchy).
pub fn evaluate(
    ctx: &GateContext<'_>,
    data: &mut Data,
    id: usize,
    grasp: &crate::scene::Grasp,
    all_stages: bool,
    clock: &mut StageClock,
) -> CandidateTrace {
    let s = ctx.settings;
    let model = ctx.model;
    let n = ctx.object.len();
    let tcp = clock.time("fuse", || super::fuse::fuse(ctx.object, &grasp.pose));
    let mut c = CandidateTrace {
        id,
        confidence: grasp.confidence,
        source_id: grasp.source_id.clone(),
        tcp: tcp.iter().map(pose_row).collect(),
        verdict: Verdict::Passed,
        stages: Vec::new(),
        failures: Vec::new(),
        log_likelihood: Vec::new(),
        joints: None,
        ik_pos_err: Vec::new(),
        ik_rot_err: Vec::new(),
        sigma_min: Vec::new(),
        kappa: Vec::new(),
        limit_margin: Vec::new(),
        features: Features::default(),
        score: None,
        score_terms: None,
    };
    // Records a stage; returns true when evaluation should go on.
    let record = |c: &mut CandidateTrace, r: StageResult| -> bool {
        let ok = r.passed;
        if !ok {
            if c.verdict.passed() {
                c.verdict = Verdict::Rejected {
                    stage: r.stage,
                    value: r.value,
                    threshold: r.threshold,
                    frame: r.frame,
                    quantity: r.quantity.clone(),
                };
            }
            c.failures.push(r.clone());
        }
        c.stages.push(r);
        ok || all_stages
    };

    let r = clock.time("workspace", || workspace_stage(ctx, &tcp));
    if !record(&mut c, r) {
        return c;
    }
    let (r, ll) = clock.time("qgmm", || qgmm_stage(ctx, &tcp));
    c.features.mean_log_likelihood = Some(ll.iter().sum::<f64>() / ll.len() as f64);
    c.log_likelihood = ll;
    if !record(&mut c, r) {
        return c;
    }

    // IK: start from home with restarts, end warm from the start solution, then sequential.
    let ik = &s.ik;
    let base = IkOptions {
        tol_pos_m: ik.tight_pos_m,
        tol_rot_rad: ik.tight_rot_rad,
        max_iters: ik.max_iters,
        restarts: ik.start_restarts,
        seed: candidate_seed(s, id),
        l0_m: s.l0_m,
        ..IkOptions::default()
    };
    let mut q0 = vec![0.0; model.dof()];
    let rs = clock.time("start_ik", || {
        robot::solve_into(model, data, &tcp[0], &ctx.home, &base, &mut q0)
    });
    let r = ik_stage(
        StageId::StartIk,
        rs.pos_err,
        rs.rot_err,
        ik.endpoint_pos_m,
        ik.endpoint_rot_rad,
        0,
    );
    if !record(&mut c, r) {
        return c;
    }
    let mut qe = vec![0.0; model.dof()];
    let end_opts = IkOptions {
        restarts: ik.end_restarts,
        seed: base.seed ^ 0xE,
        ..base
    };
    let re = clock.time("end_ik", || {
        robot::solve_into(model, data, &tcp[n - 1], &q0, &end_opts, &mut qe)
    });
    let r = ik_stage(
        StageId::EndIk,
        re.pos_err,
        re.rot_err,
        ik.endpoint_pos_m,
        ik.endpoint_rot_rad,
        n - 1,
    );
    if !record(&mut c, r) {
        return c;
    }
    let seq_opts = SeqOptions {
        ik: IkOptions {
            max_iters: ik.sequential_max_iters,
            restarts: 0,
            ..base
        },
        endpoint_pos_m: ik.endpoint_pos_m,
        endpoint_rot_rad: ik.endpoint_rot_rad,
        intermediate_pos_m: ik.intermediate_pos_m,
        intermediate_rot_rad: ik.intermediate_rot_rad,
    };
    let seq = clock.time("full_ik", || {
        robot::solve_sequence(model, data, &tcp, &q0, &seq_opts, !all_stages)
    });
    let r = match seq.first_failure {
        Some(t) => {
            let (tp, tr) = robot::sequential::acceptance(&seq_opts, t, n);
            ik_stage(StageId::FullIk, seq.pos_err[t], seq.rot_err[t], tp, tr, t)
        }
        None => {
            let (t, _) =
                seq.pos_err
                    .iter()
                    .enumerate()
                    .fold(
                        (0, f64::NEG_INFINITY),
                        |a, (t, &v)| if v > a.1 { (t, v) } else { a },
                    );
            pass(
                StageId::FullIk,
                seq.pos_err[t],
                robot::sequential::acceptance(&seq_opts, t, n).0,
                Some(t),
                "IK position residual (m) <= tolerance",
            )
        }
    };
    let ratio: f64 = (0..seq.q.len())
        .map(|t| {
            let (tp, tr) = robot::sequential::acceptance(&seq_opts, t, n);
            (seq.pos_err[t] / tp).max(seq.rot_err[t] / tr)
        })
        .sum::<f64>()
        / seq.q.len().max(1) as f64;
    c.features.ik_residual_ratio = Some(ratio);
    c.features.ik_residual_sum = Some(
        seq.pos_err
            .iter()
            .zip(&seq.rot_err)
            .map(|(p, r)| p / s.l0_m + r)
            .sum(),
    );
    c.ik_pos_err = seq.pos_err.clone();
    c.ik_rot_err = seq.rot_err.clone();
    let complete = seq.q.len() == n;
    c.joints = Some(seq.q);
    if !record(&mut c, r) || !complete {
        return c;
    }
    let joints = c.joints.clone().unwrap_or_default();

    // Per-frame metrics: joint-limit margin, conditioning.
    clock.time("joint_limit", || {
        c.limit_margin = joints
            .iter()
            .map(|q| robot::joint_limit_margin(model, q, s.eps))
            .collect();
    });
    let (mt, mv) =
        c.limit_margin
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |a, (t, v)| if v < a.1 { (t, v) } else { a },
            );
    c.features.min_limit_margin = Some(mv);
    let ql = "normalised joint-limit margin >= epsilon_limit";
    let r = match c
        .limit_margin
        .iter()
        .position(|&m| m < s.joint_limit_margin)
    {
        Some(t) => fail(
            StageId::JointLimit,
            c.limit_margin[t],
            s.joint_limit_margin,
            Some(t),
            ql,
        ),
        None => pass(StageId::JointLimit, mv, s.joint_limit_margin, Some(mt), ql),
    };
    let go_on = record(&mut c, r);

    let steps: Vec<f64> = joints
        .windows(2)
        .map(|w| wrapped_step(model, &w[0], &w[1]))
        .collect();
    let (st, sv) = steps
        .iter()
        .copied()
        .enumerate()
        .fold((0, 0.0_f64), |a, (t, v)| if v > a.1 { (t, v) } else { a });
    c.features.max_joint_step = Some(sv);
    // Peak joint speed against the URDF velocity limits (diagnostic column).
    let mut peak = (0.0_f64, 0usize);
    for (t, w) in joints.windows(2).enumerate() {
        let dt = ctx.times[t + 1] - ctx.times[t];
        for (j, joint) in model.joints.iter().enumerate() {
            let d = if joint.wraps() {
                crate::math::wrap_angle(w[1][j] - w[0][j])
            } else {
                w[1][j] - w[0][j]
            };
            let ratio = d.abs() / dt / joint.velocity;
            if ratio > peak.0 {
                peak = (ratio, j);
            }
        }
    }
    c.features.peak_speed_ratio = Some(peak.0);
    c.features.peak_speed_joint = Some(model.joints[peak.1].name.clone());

    let go_on = go_on && {
        let qc = "joint step norm (rad) <= epsilon_dq";
        let r = clock.time("continuity", || {
            match steps.iter().position(|&d| d > s.continuity_max_step_rad) {
                Some(t) => fail(
                    StageId::Continuity,
                    steps[t],
                    s.continuity_max_step_rad,
                    Some(t + 1),
                    qc,
                ),
                None => pass(
                    StageId::Continuity,
                    sv,
                    s.continuity_max_step_rad,
                    Some(st + 1),
                    qc,
                ),
            }
        });
        record(&mut c, r)
    };
    // Conditioning along the trajectory (always computed once the joint trajectory is
    // complete: the singularity map shows every candidate that has one).
    clock.time("singularity", || {
        for q in &joints {
            robot::jacobian(model, data, q);
            let k = robot::conditioning(data, s.l0_m);
            c.sigma_min.push(k.sigma_min);
            c.kappa.push(k.kappa);
        }
    });
    let (smt, smv) =
        c.sigma_min
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |a, (t, v)| if v < a.1 { (t, v) } else { a },
            );
    let (_, kv) = c
        .kappa
        .iter()
        .copied()
        .enumerate()
        .fold((0, 0.0_f64), |a, (t, v)| if v > a.1 { (t, v) } else { a });
    c.features.worst_sigma_min = Some(smv);
    c.features.worst_kappa = Some(kv);
    if !go_on {
        return c;
    }
    let bad_sigma = c.sigma_min.iter().position(|&v| v < s.sigma_min_safe);
    let bad_kappa = c.kappa.iter().position(|&v| v > s.kappa_safe);
    let r = match (bad_sigma, bad_kappa) {
        (Some(a), b) if b.is_none_or(|b| a <= b) => fail(
            StageId::Singularity,
            c.sigma_min[a],
            s.sigma_min_safe,
            Some(a),
            "sigma_min(J_s) >= sigma_safe",
        ),
        (_, Some(b)) => fail(
            StageId::Singularity,
            c.kappa[b],
            s.kappa_safe,
            Some(b),
            "kappa(J_s) <= kappa_safe",
        ),
        _ => pass(
            StageId::Singularity,
            smv,
            s.sigma_min_safe,
            Some(smt),
            "sigma_min(J_s) >= sigma_safe",
        ),
    };
    if !record(&mut c, r) {
        return c;
    }
    if s.joint_speed_stage {
        let limit = s.joint_speed_fraction;
        let q = "peak joint speed / URDF velocity limit <= fraction";
        let r = if peak.0 > limit {
            fail(StageId::JointSpeed, peak.0, limit, None, q)
        } else {
            pass(StageId::JointSpeed, peak.0, limit, None, q)
        };
        record(&mut c, r);
    }
    c
}

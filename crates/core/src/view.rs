//! Display values derived from a [`crate::plan::Trace`], computed in one place so that the
//! recorder and the panel show the same numbers (docs/ARCHITECTURE.md#trace-contract). Pure
//! functions of trace values; nothing here plans.

/// The singularity map shows σ_min(J_s) down to this floor; a smaller value sits on the map's
/// edge (its label keeps the value).
pub const MAP_SIGMA_FLOOR: f64 = 1e-4;
/// The singularity map shows κ(J_s) up to this ceiling.
pub const MAP_KAPPA_CEIL: f64 = 1e5;
/// Where an infinite κ (a singular configuration) is drawn in the κ series, in decades.
pub const LOG_KAPPA_INF: f64 = 6.0;

/// log10 κ for a per-frame series: κ ≥ 1 always; κ = ∞ is drawn at [`LOG_KAPPA_INF`].
pub fn log_kappa(kappa: f64) -> f64 {
    if kappa.is_finite() {
        kappa.max(1.0).log10()
    } else {
        LOG_KAPPA_INF
    }
}

/// The singularity map's x coordinate: log10 σ_min(J_s), floored at [`MAP_SIGMA_FLOOR`].
pub fn map_x(sigma_min: f64) -> f64 {
    // NaN (no value) sits on the floor too.
    if sigma_min > MAP_SIGMA_FLOOR {
        sigma_min.log10()
    } else {
        MAP_SIGMA_FLOOR.log10()
    }
}

/// The singularity map's y coordinate: log10 κ(J_s), within `[0, log10 MAP_KAPPA_CEIL]`.
pub fn map_y(kappa: f64) -> f64 {
    log_kappa(kappa).min(MAP_KAPPA_CEIL.log10())
}

/// Every link's frame (base frame, [`crate::robot::Model::links`] order) at every waypoint of
/// `joints`, for drawing the robot; `None` when a waypoint's length is not the chain's.
pub fn link_frames(
    model: &crate::robot::Model,
    joints: &[Vec<f64>],
) -> Option<Vec<Vec<crate::math::Pose>>> {
    if joints.iter().any(|q| q.len() != model.dof()) {
        return None;
    }
    let mut data = crate::robot::Data::new(model);
    Some(
        joints
            .iter()
            .map(|q| crate::robot::fk_all_links(model, &mut data, q))
            .collect(),
    )
}

/// A stage value or threshold as the CLI, the recorder and the panel print it: four decimals,
/// or three significant decimals in scientific notation below 1e-3 and from 1e4 on (κ near a
/// singularity, σ close to 0); `inf` and `NaN` as such.
pub fn fmt_value(v: f64) -> String {
    if !v.is_finite() {
        format!("{v}")
    } else if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e4) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// A candidate's point on the singularity map: (worst σ_min, worst κ) in decades.
pub fn map_point(sigma_min: f64, kappa: f64) -> [f64; 2] {
    [map_x(sigma_min), map_y(kappa)]
}

/// The quantity the `dynamics` stage decided on under `s` (the peak nearest, or furthest
/// past, its scaled limit), for the panel's and the recording's limit-use plot.
pub fn decisive_quantity(
    d: &crate::plan::dynamics::DynamicsTrace,
    s: &crate::plan::settings::DynamicsSettings,
) -> Option<crate::plan::stage::Quantity> {
    use crate::plan::dynamics::factor;
    d.peaks
        .iter()
        .max_by(|a, b| {
            let ra = a.value.abs() / (a.limit * factor(s, a.quantity));
            let rb = b.value.abs() / (b.limit * factor(s, b.quantity));
            ra.total_cmp(&rb)
        })
        .map(|p| p.quantity)
}

/// Per joint, `|x_k| / (limit × factor)` of quantity `q` at every frame (1 = at the scaled
/// limit), from the trace's series and limits (`info`, the trace's `dynamics`); `None` for a
/// joint without a limit of `q`.
pub fn limit_use(
    info: &crate::plan::dynamics::DynamicsInfo,
    d: &crate::plan::dynamics::DynamicsTrace,
    q: crate::plan::stage::Quantity,
) -> Vec<Option<Vec<f64>>> {
    use crate::plan::stage::Quantity;
    let Some(l) = info.limits(q) else {
        return Vec::new();
    };
    let series = match q {
        Quantity::Velocity => &d.velocity,
        Quantity::Acceleration => &d.acceleration,
        Quantity::Jerk => &d.jerk,
        Quantity::Effort => &d.torque,
    };
    l.limits
        .iter()
        .enumerate()
        .map(|(j, lim)| {
            let lim = (*lim)? * l.factor;
            (!series.is_empty()).then(|| {
                series
                    .rows()
                    .map(|row| row.get(j).map_or(f64::NAN, |x| x.abs() / lim))
                    .collect()
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_print_in_fixed_or_scientific_notation_by_magnitude() {
        assert_eq!(fmt_value(0.0), "0.0000");
        assert_eq!(fmt_value(0.0194), "0.0194");
        assert_eq!(fmt_value(1234.5), "1234.5000");
        assert_eq!(fmt_value(12346.0), "1.235e4");
        assert_eq!(fmt_value(-2.5e-4), "-2.500e-4");
        assert_eq!(fmt_value(f64::INFINITY), "inf");
        assert_eq!(fmt_value(f64::NAN), "NaN");
    }

    #[test]
    fn log_kappa_is_at_least_zero_and_infinity_has_a_place() {
        assert_eq!(log_kappa(0.5), 0.0);
        assert!((log_kappa(100.0) - 2.0).abs() < 1e-15);
        assert_eq!(log_kappa(f64::INFINITY), LOG_KAPPA_INF);
    }

    #[test]
    fn the_map_floors_sigma_and_caps_kappa_once() {
        assert!((map_x(1e-2) + 2.0).abs() < 1e-15);
        assert_eq!(map_x(1e-9), MAP_SIGMA_FLOOR.log10());
        assert_eq!(map_x(0.0), MAP_SIGMA_FLOOR.log10());
        assert_eq!(map_x(f64::NAN), MAP_SIGMA_FLOOR.log10());
        assert_eq!(map_y(1e9), 5.0);
        assert_eq!(map_y(f64::INFINITY), 5.0);
        assert_eq!(map_point(1.0, 1.0), [0.0, 0.0]);
    }

    /// Limit use divides by the scaled limit, per joint, and skips unlimited joints.
    #[test]
    fn limit_use_is_over_the_scaled_limit() {
        use crate::plan::dynamics::{DynamicsInfo, DynamicsTrace, QuantityLimits};
        use crate::plan::stage::Quantity;
        let info = DynamicsInfo {
            joints: vec!["a".into(), "b".into()],
            quantities: vec![QuantityLimits {
                quantity: Quantity::Acceleration,
                limits: vec![Some(10.0), None],
                factor: 0.5,
                source: "test".into(),
            }],
            skipped: Vec::new(),
            payload_kg: None,
            payload: "none".into(),
        };
        let d = DynamicsTrace {
            acceleration: crate::math::series::FrameSeries::from_rows(&[
                vec![-2.5, 7.0],
                vec![5.0, 1.0],
            ])
            .unwrap(),
            ..DynamicsTrace::default()
        };
        let u = super::limit_use(&info, &d, Quantity::Acceleration);
        assert_eq!(u, vec![Some(vec![0.5, 1.0]), None]);
        assert!(super::limit_use(&info, &d, Quantity::Jerk).is_empty());
    }
}

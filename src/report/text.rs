//! The compact human-readable summary printed after a run.

use super::summary::Summary;
use std::fmt::Write as _;

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("n/a".into(), |x| format!("{x:.6} {unit}"))
}

/// The compact human-readable summary printed after a run.
pub fn format_summary(s: &Summary) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{} ({} dynamics, {} robots): {}, {:.3} s simulated in {} steps",
        s.name, s.dynamics, s.robots, s.outcome, s.simulated_time, s.steps
    );
    let ratio = if s.gamma_initial > 0.0 {
        s.gamma_final / s.gamma_initial
    } else {
        0.0
    };
    let _ = writeln!(
        o,
        "  gamma            {:.6e} -> {:.6e} (ratio {:.3e})",
        s.gamma_initial, s.gamma_final, ratio
    );
    let _ = writeln!(
        o,
        "  converged        {}",
        s.time_to_converge.map_or("not converged".into(), |t| format!(
            "at t = {t:.3} s (gamma < 1e-6 gamma0)"
        ))
    );
    let _ = writeln!(
        o,
        "  gamma rate       fitted {} (theory for equal gains, static target: {:.6} 1/s)",
        opt(s.fitted_gamma_rate, "1/s"),
        s.theoretical_gamma_rate
    );
    let pair = s
        .min_inter_robot_pair
        .map_or(String::new(), |(i, j)| format!(" (r{i}-r{j})"));
    let _ = writeln!(o, "  min robot-robot  {}{pair}", opt(s.min_inter_robot_distance, "m"));
    let _ = writeln!(o, "  min robot-target {}", opt(s.min_robot_target_distance, "m"));
    let _ = writeln!(o, "  peak speed       {:.6} m/s", s.peak_speed);
    let r = &s.rotation_initial;
    let axis = r
        .axis
        .map_or("-".into(), |a| format!("({:.4}, {:.4}, {:.4})", a[0], a[1], a[2]));
    let _ = writeln!(
        o,
        "  R at t = 0       {:.4} rad ({:.2} deg) about {axis}",
        r.angle_rad,
        r.angle_rad.to_degrees()
    );
    if let Some(c) = &s.connectivity {
        let _ = writeln!(
            o,
            "  connectivity     radius {} m: desired graph {} ({} edges), {} of the initial graph; {}",
            c.comm_radius,
            if c.desired_graph_connected {
                "connected"
            } else {
                "NOT connected"
            },
            c.desired_edges,
            if c.desired_subgraph_of_initial {
                "a subgraph"
            } else {
                "NOT a subgraph"
            },
            if c.lost_desired_edges.is_empty() {
                "no desired edge lost".to_string()
            } else {
                format!("desired edges lost: {:?}", c.lost_desired_edges)
            }
        );
    }
    for v in &s.expectations {
        let _ = writeln!(
            o,
            "  expect {:<26} {}: {}",
            v.name,
            if v.passed { "ok" } else { "FAILED" },
            v.detail
        );
    }
    if let Some(c) = &s.contacts {
        let first = c.first_contact_time.map_or("-".into(), |t| format!("{t:.3} s"));
        let _ = writeln!(
            o,
            "  contacts ({})  robot-robot {}, robot-target {}, first at {first}",
            c.source, c.robot_robot, c.robot_target
        );
        for p in &c.pairs {
            let _ = writeln!(o, "    {}-{}: {} at {:.3} s", p.a, p.b, p.count, p.first_time);
        }
    }
    o
}

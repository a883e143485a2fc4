//! Target motion models: the target is scripted, not controlled.

use nalgebra::Vector3;

/// How the target moves (validated, SI units).
#[derive(Debug, Clone, PartialEq)]
pub enum TargetMotion {
    /// No target: the robots run the formation-only law (23).
    None,
    Static(Vector3<f64>),
    /// p(t) = center + drift·t + amplitude ⊙ sin(omega ⊙ t + phase), per
    /// axis; omega in rad/s, phase in rad (Fig. 5). Zero amplitude gives
    /// constant-velocity motion.
    Sinusoid {
        center: Vector3<f64>,
        drift: Vector3<f64>,
        amplitude: Vector3<f64>,
        omega: Vector3<f64>,
        phase: Vector3<f64>,
    },
    /// Straight segments through `points` at constant `speed` (m/s),
    /// starting at the first point at t = 0 and stopping at the last.
    Waypoints {
        points: Vec<Vector3<f64>>,
        speed: f64,
    },
}

impl TargetMotion {
    pub fn exists(&self) -> bool {
        !matches!(self, TargetMotion::None)
    }

    /// Position at time t (None when there is no target).
    pub fn position(&self, t: f64) -> Option<Vector3<f64>> {
        Some(match self {
            TargetMotion::None => return None,
            TargetMotion::Static(p) => *p,
            TargetMotion::Sinusoid {
                center,
                drift,
                amplitude,
                omega,
                phase,
            } => center + drift * t + amplitude.component_mul(&(omega * t + phase).map(f64::sin)),
            TargetMotion::Waypoints { points, speed } => {
                let (seg, along) = waypoint_segment(points, speed * t);
                match seg {
                    Some(k) => points[k] + (points[k + 1] - points[k]).normalize() * along,
                    None => *points.last().unwrap_or(&Vector3::zeros()),
                }
            }
        })
    }

    /// Velocity at time t (the analytic derivative; what a friendly target
    /// broadcasts for feed-forward).
    pub fn velocity(&self, t: f64) -> Option<Vector3<f64>> {
        Some(match self {
            TargetMotion::None => return None,
            TargetMotion::Static(_) => Vector3::zeros(),
            TargetMotion::Sinusoid {
                drift,
                amplitude,
                omega,
                phase,
                ..
            } => {
                drift
                    + amplitude
                        .component_mul(omega)
                        .component_mul(&(omega * t + phase).map(f64::cos))
            }
            TargetMotion::Waypoints { points, speed } => match waypoint_segment(points, speed * t).0 {
                Some(k) => (points[k + 1] - points[k]).normalize() * *speed,
                None => Vector3::zeros(),
            },
        })
    }
}

/// The segment index that arc length `s` falls on and the distance along it;
/// `None` past the end. Zero-length segments are skipped.
fn waypoint_segment(points: &[Vector3<f64>], mut s: f64) -> (Option<usize>, f64) {
    for k in 0..points.len().saturating_sub(1) {
        let len = (points[k + 1] - points[k]).norm();
        if len == 0.0 {
            continue;
        }
        if s < len {
            return (Some(k), s);
        }
        s -= len;
    }
    (None, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn sinusoid_velocity_is_the_derivative_of_position() {
        let m = TargetMotion::Sinusoid {
            center: Vector3::new(1.0, 2.0, 3.0),
            drift: Vector3::new(0.1, 0.0, -0.05),
            amplitude: Vector3::new(0.5, 0.3, 0.0),
            omega: Vector3::new(0.4, 0.7, 1.0),
            phase: Vector3::new(0.0, 1.0, 0.0),
        };
        let (t, h) = (2.3, 1e-6);
        let fd = (m.position(t + h).unwrap() - m.position(t - h).unwrap()) / (2.0 * h);
        assert_relative_eq!(fd, m.velocity(t).unwrap(), epsilon = 1e-8);
        assert_relative_eq!(m.position(0.0).unwrap(), Vector3::new(1.0, 2.0 + 0.3 * 1f64.sin(), 3.0));
    }

    #[test]
    fn waypoints_move_at_constant_speed_and_stop_at_the_end() {
        let m = TargetMotion::Waypoints {
            points: vec![
                Vector3::zeros(),
                Vector3::new(1.0, 0.0, 0.0),
                Vector3::new(1.0, 2.0, 0.0),
            ],
            speed: 0.5,
        };
        assert_relative_eq!(m.position(1.0).unwrap(), Vector3::new(0.5, 0.0, 0.0));
        assert_relative_eq!(m.position(4.0).unwrap(), Vector3::new(1.0, 1.0, 0.0));
        assert_relative_eq!(m.velocity(4.0).unwrap(), Vector3::new(0.0, 0.5, 0.0));
        assert_relative_eq!(m.position(100.0).unwrap(), Vector3::new(1.0, 2.0, 0.0));
        assert_eq!(m.velocity(100.0).unwrap(), Vector3::zeros());
    }
}

//! The enclosing law on what each robot knows (docs/theory.md, "Limited
//! knowledge"). Robot i works in its own frame (P_i; the identity with
//! `frames: Global`) on its known set S_i — itself, the target (sensed by
//! every robot) and the robots in S_i — with stale entries as they are:
//! * `Known`: law (6), u_i = K_i (q_Ni − R_i c_Ni), R_i from i's own Kabsch
//!   over S_i = every robot it knows (sensed or relayed);
//! * `Neighbours`: S_i = the robots it senses now (G_s), and the formation
//!   terms of those neighbours too:
//!   u_i = K_i/(1 + |N_i|) [(q_Ni − R_i c_Ni) + Σ_{j∈N_i} (q_ji − R_i c_ji)].
//!
//! With S_i = everyone, fresh, both reduce to a law whose every error
//! decays at rate K: `Known` is exactly (6); `Neighbours` is the
//! normalised pinned consensus (see docs/theory.md for its rate).

use super::knowledge::Knowledge;
use super::params::KnowledgeLaw;
use crate::control::kabsch;
use nalgebra::{Matrix3, Vector3};

/// What the law needs besides the knowledge.
pub struct LawInputs<'a> {
    /// c_i per robot.
    pub offsets: &'a [Vector3<f64>],
    /// K_i per robot (1/s).
    pub gains: &'a [f64],
    /// P_i per robot (empty: one global frame).
    pub frames: &'a [Matrix3<f64>],
    /// Each robot's measured target position minus its own true position
    /// (world-aligned), i.e. q_N − q_i with the robot's sensing noise.
    pub target_rel: &'a [Vector3<f64>],
    /// Added to every command (target feed-forward), world frame.
    pub feedforward: Option<Vector3<f64>>,
    pub max_speed: Option<f64>,
}

/// The age statistics of what the law used at one update.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Used {
    /// Σ age over (robot, other robot) entries used, their count and the largest age (s).
    pub age_sum: f64,
    pub entries: u64,
    pub age_max: f64,
}

/// One command per robot (world frame) into `out`.
pub fn commands(kn: &Knowledge, t: f64, law: KnowledgeLaw, inp: &LawInputs, out: &mut [Vector3<f64>]) -> Used {
    let n = inp.offsets.len();
    let mut used = Used::default();
    let mut set: Vec<(Vector3<f64>, Vector3<f64>)> = Vec::with_capacity(n + 1);
    for (i, out_i) in out.iter_mut().enumerate().take(n) {
        let p = inp.frames.get(i).copied().unwrap_or_else(Matrix3::identity);
        let ci = inp.offsets[i];
        // (c_k, x_k): desired and known positions relative to robot i, in its frame.
        set.clear();
        set.push((Vector3::zeros(), p * inp.target_rel[i]));
        let row = kn.row(i);
        match law {
            KnowledgeLaw::Known => {
                for (k, e) in row.iter().enumerate() {
                    if e.is_known() {
                        set.push((inp.offsets[k], p * e.rel));
                        if k != i {
                            let age = t - e.stamp;
                            used.age_sum += age;
                            used.entries += 1;
                            used.age_max = used.age_max.max(age);
                        }
                    }
                }
            }
            KnowledgeLaw::Neighbours => {
                set.push((ci, Vector3::zeros()));
                for &j in kn.sensing_graph().neighbours(i) {
                    set.push((inp.offsets[j], p * row[j].rel));
                    used.entries += 1;
                }
            }
        }
        let m = set.len() as f64;
        let c_mean = set.iter().map(|s| s.0).sum::<Vector3<f64>>() / m;
        let x_mean = set.iter().map(|s| s.1).sum::<Vector3<f64>>() / m;
        let mut a = Matrix3::zeros();
        for (c, x) in &set {
            kabsch::accumulate(&mut a, &(c - c_mean), &(x - x_mean));
        }
        let r = kabsch::rotation(&a).rotation;
        let x_target = set[0].1;
        let k = inp.gains[i];
        let u_local = match law {
            KnowledgeLaw::Known => k * (x_target + r * ci),
            KnowledgeLaw::Neighbours => {
                // set[1] is robot i itself (c_i, 0); set[2..] its neighbours.
                let mut sum = x_target + r * ci;
                for (c, x) in &set[2..] {
                    sum += x - r * (c - ci);
                }
                k * sum / (set.len() - 1) as f64
            }
        };
        let mut u = p.transpose() * u_local;
        if let Some(v) = inp.feedforward {
            u += v;
        }
        if let Some(vmax) = inp.max_speed {
            let s = u.norm();
            if s > vmax {
                u *= vmax / s;
            }
        }
        *out_i = u;
    }
    used
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::comms::params::{CommsParams, Relay};
    use crate::control::enclosing::{random_rotations, Controller, ControllerParams, Frames, Law, Measurement};

    fn octahedron() -> Vec<Vector3<f64>> {
        crate::formation::Shape::Octahedron { radius: 1.0 }.offsets()
    }

    fn starts() -> Vec<Vector3<f64>> {
        vec![
            Vector3::new(0.3, -1.2, 0.4),
            Vector3::new(1.5, 0.2, -0.3),
            Vector3::new(-0.8, 0.9, 1.1),
            Vector3::new(0.1, 1.7, -0.9),
            Vector3::new(-1.4, -0.6, 0.2),
            Vector3::new(0.9, -0.4, 1.6),
        ]
    }

    /// With a sensing range covering everyone, the `Known` law is law (6)
    /// to round-off, in a global frame and in random local frames alike
    /// (independent computation: `control::enclosing`'s controller).
    #[test]
    fn known_law_with_full_knowledge_is_law_6() {
        let offsets = octahedron();
        let pos = starts();
        let target = Vector3::new(0.2, 0.1, -0.1);
        for frames in [Frames::Global, Frames::Local { seed: 4 }] {
            let params = ControllerParams {
                frames,
                ..ControllerParams::law_only(1.3)
            };
            let mut ctl = Controller::new(params, Law::Enclosing, offsets.clone());
            let m = Measurement {
                robots: &pos,
                target: Some(target),
                target_velocity: None,
            };
            let mut want = vec![Vector3::zeros(); 6];
            ctl.solve_and_command(&m, &ctl.nominal_gains(), &mut want);
            let mut kn = Knowledge::new(
                6,
                CommsParams {
                    sensing_range: 100.0,
                    sensing_delay_updates: 0,
                    radio: None,
                    relay: Relay::None,
                    law: KnowledgeLaw::Known,
                },
            );
            kn.update(0.0, &pos, None);
            let rot = match frames {
                Frames::Global => Vec::new(),
                Frames::Local { seed } => random_rotations(6, seed),
            };
            let target_rel: Vec<_> = pos.iter().map(|q| target - q).collect();
            let mut got = vec![Vector3::zeros(); 6];
            let inp = LawInputs {
                offsets: &offsets,
                gains: &[1.3; 6],
                frames: &rot,
                target_rel: &target_rel,
                feedforward: None,
                max_speed: None,
            };
            let used = commands(&kn, 0.0, KnowledgeLaw::Known, &inp, &mut got);
            assert_eq!(used.entries, 30);
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).norm() < 1e-12, "{frames:?}: {g} vs {w}");
            }
        }
    }

    /// A robot already in its slot (every neighbour and the target where
    /// R c says) gets a zero `Neighbours` command, for any rotation of the
    /// formation; a robot displaced by δ alone, with all neighbours in
    /// place and R fixed by them, is pulled back along −δ.
    #[test]
    fn neighbour_law_vanishes_in_formation_and_restores_a_displaced_robot() {
        let offsets = octahedron();
        let r = random_rotations(1, 9)[0];
        let target = Vector3::new(1.0, -2.0, 0.5);
        let mut pos: Vec<_> = offsets.iter().map(|c| target + r * c).collect();
        let params = CommsParams {
            sensing_range: 1.5, // the octahedron's edge √2: each robot senses its 4 neighbours
            sensing_delay_updates: 0,
            radio: None,
            relay: Relay::None,
            law: KnowledgeLaw::Neighbours,
        };
        let run = |pos: &[Vector3<f64>]| {
            let mut kn = Knowledge::new(6, params);
            kn.update(0.0, pos, None);
            let target_rel: Vec<_> = pos.iter().map(|q| target - q).collect();
            let mut out = vec![Vector3::zeros(); 6];
            let inp = LawInputs {
                offsets: &offsets,
                gains: &[1.0; 6],
                frames: &[],
                target_rel: &target_rel,
                feedforward: None,
                max_speed: None,
            };
            commands(&kn, 0.0, KnowledgeLaw::Neighbours, &inp, &mut out);
            (out, kn.sensing_graph().neighbours(0).len())
        };
        let (u, deg) = run(&pos);
        assert_eq!(deg, 4);
        assert!(u.iter().all(|u| u.norm() < 1e-12), "{u:?}");
        let delta = Vector3::new(0.02, -0.01, 0.015);
        pos[0] += delta;
        let (u, _) = run(&pos);
        assert!(u[0].dot(&delta) < -0.5 * delta.norm_squared(), "{} vs {delta}", u[0]);
    }
}

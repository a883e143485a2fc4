//! The communication layer of one run: at each control update, the
//! robots sense (with their sensing delay and noise), exchange and merge
//! messages, and each computes its command from what it knows; the stats
//! observe it all. `sim::run` calls [`CommsRun::tick`] instead of the
//! all-knowing controller when a world has `comms`.

use super::knowledge::Knowledge;
use super::law::{self, LawInputs};
use super::params::CommsParams;
use super::stats::{CommsStats, CommsSummary};
use crate::sensing::SensorNoise;
use nalgebra::{Matrix3, Vector3};
use std::collections::VecDeque;

/// Controller settings the limited-knowledge law honours.
#[derive(Debug, Clone)]
pub struct LawSettings {
    pub offsets: Vec<Vector3<f64>>,
    /// P_i per robot (empty: one global frame).
    pub frames: Vec<Matrix3<f64>>,
    pub target_feedforward: bool,
    pub max_speed: Option<f64>,
    /// K (1/s), for the delay theory.
    pub gain: f64,
}

pub struct CommsRun {
    knowledge: Knowledge,
    stats: CommsStats,
    settings: LawSettings,
    noise: Option<SensorNoise>,
    /// The last m + 1 updates' (true robot positions, target): the robots
    /// act on the oldest.
    history: VecDeque<(f64, Vec<Vector3<f64>>, Vector3<f64>)>,
    target_rel: Vec<Vector3<f64>>,
    updates: usize,
    /// s, the control period.
    period: f64,
}

impl CommsRun {
    /// For `updates` control updates; `noise` = (σ, seed) of sensing noise.
    /// `period` (s) is the control period.
    pub fn new(
        params: CommsParams,
        settings: LawSettings,
        noise: Option<(f64, u64)>,
        updates: usize,
        period: f64,
    ) -> Self {
        let n = settings.offsets.len();
        Self {
            knowledge: Knowledge::new(n, params),
            stats: CommsStats::new(updates),
            noise: noise.map(|(std, seed)| SensorNoise::new(std, seed)),
            settings,
            history: VecDeque::new(),
            target_rel: vec![Vector3::zeros(); n],
            updates: 0,
            period,
        }
    }

    pub fn knowledge(&self) -> &Knowledge {
        &self.knowledge
    }

    /// One control update at `t`: true positions in, one world-frame
    /// command per robot out (gains K_i per robot).
    pub fn tick(
        &mut self,
        t: f64,
        positions: &[Vector3<f64>],
        target: Vector3<f64>,
        target_velocity: Option<Vector3<f64>>,
        gains: &[f64],
        out: &mut [Vector3<f64>],
    ) {
        let p = *self.knowledge.params();
        let m = p.sensing_delay_updates;
        // Before t = 0 the robots are taken to have sat at their starts
        // (the delayed model's constant initial history).
        if self.history.len() > m {
            self.history.pop_front();
        }
        self.history.push_back((t, positions.to_vec(), target));
        let (t_seen, seen, target_seen) = self.history.front().expect("just pushed");
        // Measured m periods ago (during the first m updates: the start,
        // standing for the history before t = 0).
        let _ = t_seen;
        let t_seen = t - m as f64 * self.period;
        self.knowledge.update_measured(t, t_seen, seen, self.noise.as_mut());
        for (i, r) in self.target_rel.iter_mut().enumerate() {
            *r = target_seen - seen[i];
            if let Some(noise) = &mut self.noise {
                noise.perturb(r);
            }
        }
        let inp = LawInputs {
            offsets: &self.settings.offsets,
            gains,
            frames: &self.settings.frames,
            target_rel: &self.target_rel,
            feedforward: target_velocity.filter(|_| self.settings.target_feedforward),
            max_speed: self.settings.max_speed,
        };
        let used = law::commands(&self.knowledge, t, p.law, &inp, out);
        self.stats
            .observe(t, &self.knowledge, &used, self.knowledge.radio_sampled());
        self.updates += 1;
    }

    pub fn finish(self, time_to_converge: Option<f64>) -> CommsSummary {
        let m = self.knowledge.params().sensing_delay_updates;
        let delay = (m > 0).then(|| super::stats::DelayTheory::new(self.settings.gain, self.period, m));
        self.stats.finish(&self.knowledge, time_to_converge, delay)
    }
}

impl CommsRun {
    /// The layer of a scenario with `comms` (`None` without).
    pub fn for_scenario(s: &crate::scenario::Scenario) -> Option<Self> {
        let params = s.comms?;
        let stride = s.control_stride?;
        let frames = match s.controller.frames {
            crate::control::enclosing::Frames::Global => Vec::new(),
            crate::control::enclosing::Frames::Local { seed } => {
                crate::control::enclosing::random_rotations(s.robot_count(), seed)
            }
        };
        let settings = LawSettings {
            offsets: s.offsets.clone(),
            frames,
            target_feedforward: s.controller.target_feedforward,
            max_speed: s.controller.max_speed,
            gain: s.controller.gain,
        };
        let updates = s.step_count() / stride + 1;
        Some(Self::new(
            params,
            settings,
            s.sensing_noise,
            updates,
            stride as f64 * s.dt,
        ))
    }
}

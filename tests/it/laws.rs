//! The open loop (issue 23): stepping, external commands, user laws and the
//! two classical laws.

use crate::common::{load_error, scenario, simulate, world};
use dronesim::control::enclosing::{Controller, GainSchedule, Measurement};
use dronesim::{ControlLaw, Observation, Simulation};
use nalgebra::Vector3;

const TETRA: &str = r#"(name: "tetra", duration: 3.0, dt: 0.01, control_rate: 50.0,
    formation: Tetrahedron(radius: 1.0), target: Static((0.5, 0.0, 0.0)),
    robots: Positions([(2.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 2.0), (-2.0, -2.0, 0.5)]) LAW)"#;

fn tetra(extra: &str) -> dronesim::Scenario {
    scenario(&TETRA.replace("LAW", extra))
}

fn tetra_for(duration: f64, extra: &str) -> dronesim::Scenario {
    scenario(
        &TETRA
            .replace("duration: 3.0", &format!("duration: {duration:?}"))
            .replace("LAW", extra),
    )
}

#[test]
fn stepping_a_simulation_by_control_ticks_gives_the_one_call_run_bit_for_bit() {
    for s in [world("octahedron.ron"), world("formation_only_rigid.ron"), tetra("")] {
        let whole = simulate(&s);
        let mut sim = Simulation::new(&s);
        let mut ticks = 0;
        while sim.step_control() {
            assert!(sim.at_control_tick() || sim.is_finished());
            ticks += 1;
        }
        assert!(ticks > 0);
        let stepped = sim.finish();
        assert_eq!(
            stepped.summary.trajectory_hash, whole.summary.trajectory_hash,
            "{}",
            s.name
        );
        assert_eq!(stepped.summary.steps, whole.summary.steps);
    }
}

/// The caller computes the paper's law itself from the positions it reads:
/// through `set_commands` the run is the built-in one, bit for bit (so the
/// external path uses the same CBF, dynamics, metrics and recording).
#[test]
fn external_commands_from_the_papers_law_reproduce_the_built_in_run() {
    let s = tetra("");
    let whole = simulate(&s);
    let mut ctl = Controller::new(s.controller.clone(), s.law, s.offsets.clone());
    let gains = GainSchedule::nominal(s.robot_count(), s.controller.gain);
    let mut sim = Simulation::external(&s).unwrap();
    let mut u = vec![Vector3::zeros(); s.robot_count()];
    while !sim.is_finished() {
        let q = sim.positions();
        let m = Measurement {
            robots: &q,
            target: sim.target(),
            target_velocity: None,
        };
        ctl.solve_and_command(&m, &gains, &mut u);
        sim.set_commands(&u).unwrap();
        sim.step_control();
    }
    let ext = sim.finish();
    assert_eq!(ext.summary.trajectory_hash, whole.summary.trajectory_hash);
    assert!(ext.summary.gamma_final < 1e-2 * ext.summary.gamma_initial);
}

#[test]
fn set_commands_refuses_a_wrong_count_and_a_law_driven_simulation() {
    let s = tetra("");
    let mut ext = Simulation::external(&s).unwrap();
    let e = ext.set_commands(&[Vector3::zeros(); 3]).unwrap_err().to_string();
    assert!(e.contains("3 commands for 4 robots") && e.contains("help:"), "{e}");
    let mut own = Simulation::new(&s);
    assert!(own.set_commands(&[Vector3::zeros(); 4]).is_err());
}

struct Nan {
    after: f64,
}

impl ControlLaw for Nan {
    fn name(&self) -> &str {
        "nan"
    }
    fn commands(&mut self, obs: &Observation, out: &mut [Vector3<f64>]) {
        for (i, u) in out.iter_mut().enumerate() {
            *u = obs.target_from(i).unwrap().vector;
        }
        if obs.time() >= self.after {
            out[2] = Vector3::new(f64::NAN, 0.0, 0.0);
        }
    }
}

#[test]
fn a_user_law_returning_nan_ends_the_run_as_non_finite_at_that_update() {
    for rigid in [false, true] {
        let s = if rigid {
            scenario(
                &TETRA
                    .replace("dt: 0.01", "dt: 0.002")
                    .replace("LAW", ", dynamics: Rigid(vehicle: \"vehicles/crazyflie.ron\")"),
            )
        } else {
            tetra("")
        };
        let r = Simulation::with_law(&s, Box::new(Nan { after: 0.5 })).unwrap().finish();
        assert_eq!(r.summary.outcome, "non_finite");
        match r.outcome {
            dronesim::sim::outcome::Outcome::NonFinite { t, robot, .. } => {
                assert_eq!(robot, 2);
                assert!((t - 0.5).abs() < 1e-9, "t = {t}");
            }
            o => panic!("{o:?}"),
        }
    }
}

#[test]
fn gain_modulation_is_refused_for_a_law_without_a_gain() {
    let s = scenario(&TETRA.replace("LAW", ", robot_radius: 0.05, avoidance: GainModulation(factor: 0.25)"));
    let e = Simulation::with_law(&s, Box::new(Nan { after: 1e9 }))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("exposes none") && e.contains("help:"), "{e}");
    assert!(Simulation::external(&s).is_err());
}

/// Consensus in a common frame: e = q − q_N − c obeys ė = −K(L + I)e, so γ
/// decays at 2K once the fast mode K(M+1) is gone; sampled at h: each
/// period multiplies the slow mode by (1 − Kh).
#[test]
fn the_consensus_law_decays_at_its_laplacian_rate() {
    let s = tetra_for(
        8.0,
        ", controller: (gain: 1.0, law: Consensus(assume_common_frame: false))",
    );
    let r = simulate(&s);
    let theory = r.summary.theory.gamma_rate.unwrap();
    let h = 0.02;
    assert!((theory - (-2.0 * (1.0f64 - h).ln() / h)).abs() < 1e-12);
    let fitted = r.summary.fitted_gamma_rate.unwrap();
    assert!(
        (fitted - theory).abs() < 0.05 * theory,
        "fitted {fitted}, theory {theory}"
    );
    assert!(r.summary.theory.model.as_deref().unwrap().contains("consensus"));
}

#[test]
fn consensus_under_local_frames_is_refused_unless_asked_and_then_misses_the_shape() {
    let local = ", controller: (frames: Local(seed: 4), law: Consensus(assume_common_frame: ASSUME))";
    let e = load_error(&TETRA.replace("LAW", &local.replace("ASSUME", "false")));
    assert!(
        e.contains("bad.ron:3:") && e.contains("needs a common frame") && e.contains("help:"),
        "{e}"
    );
    let s = tetra_for(10.0, &local.replace("ASSUME", "true"));
    let wrong = simulate(&s);
    let right = simulate(&tetra_for(10.0, ", controller: (law: Consensus())"));
    assert!(right.summary.gamma_final < 1e-6 * right.summary.gamma_initial);
    assert!(wrong.summary.gamma_final > 1e-2 * wrong.summary.gamma_initial);
}

#[test]
fn the_distance_law_refuses_a_graph_that_is_not_rigid() {
    // Four robots and the target: 5 agents need rank 9; a 5-cycle has 5 edges.
    let law = ", controller: (law: Distance(graph: Edges([(0, 1), (1, 2), (2, 3), (3, 4), (0, 4)])))";
    let e = load_error(&TETRA.replace("LAW", law));
    assert!(
        e.contains("bad.ron:3:") && e.contains("not infinitesimally rigid") && e.contains("help:"),
        "{e}"
    );
    let e = load_error(&TETRA.replace("LAW", ", controller: (law: Distance(graph: Edges([(0, 9)])))"));
    assert!(e.contains("edge (0, 9)"), "{e}");
    // Enough edges but not rigid (the rank decides, not the count): the six
    // octahedron robots rigidly braced (K6, 15 edges, rank 12) and the
    // target (agent 6) hinged on two of them (rank 2): 17 edges ≥ 15 =
    // 3·7 − 6, rank 14.
    let mut edges: Vec<(usize, usize)> = (0..6).flat_map(|i| (i + 1..6).map(move |j| (i, j))).collect();
    edges.extend([(0, 6), (2, 6)]);
    let e = load_error(&format!(
        r#"(name: "hinge", duration: 1.0, dt: 0.01, control_rate: 50.0,
    formation: Octahedron(radius: 1.0), target: Static((0.0, 0.0, 0.0)),
    robots: Random(count: 6, seed: 1, center: (0.0, 0.0, 0.0), half_extent: (2.0, 2.0, 2.0)),
    controller: (law: Distance(graph: Edges({edges:?}))))"#
    ));
    assert!(
        e.contains("not infinitesimally rigid")
            && e.contains("(17 edges on 7 agents; a rigid one needs rank 3·7 − 6 = 15)"),
        "{e}"
    );
    // The complete graph on the tetrahedron and its centre is rigid, and
    // from this start it reaches the shape (distances are all it holds).
    let r = simulate(&tetra_for(20.0, ", controller: (law: Distance())"));
    assert_eq!(r.summary.outcome, "completed");
    assert!(
        r.summary.gamma_final < 1e-3 * r.summary.gamma_initial,
        "{}",
        r.summary.gamma_final
    );
}

/// Under a zero-order hold the consensus law's fast mode K(M + 1) takes over
/// once K·h·(M + 2) > 2: tetra (M = 4) at K = 3.6, h = 0.1 s multiplies the
/// slow mode by 0.64 and the fast one by −0.8 per period, so γ decays at
/// −2 ln 0.8 / h = 4.463 1/s, not the slow mode's 8.926; at K = 4.2 the fast
/// mode's 1 − 2.1 diverges and the world is refused.
#[test]
fn the_sampled_consensus_rate_is_its_slowest_mode_and_the_fast_mode_limit_is_checked() {
    let law = ", controller: (gain: 3.6, law: Consensus())";
    let s = scenario(
        &TETRA
            .replace("duration: 3.0", "duration: 6.0")
            .replace("control_rate: 50.0", "control_rate: 10.0")
            .replace("LAW", law),
    );
    let r = simulate(&s);
    let predicted = -2.0 * 0.8f64.ln() / 0.1;
    let theory = r.summary.theory.gamma_rate.expect("a rate");
    assert!(
        (theory - predicted).abs() < 1e-9,
        "theory {theory}, expected {predicted}"
    );
    let fitted = r.summary.fitted_gamma_rate.unwrap();
    assert!(
        (fitted - predicted).abs() < 0.05 * predicted,
        "fitted {fitted}, predicted {predicted}"
    );
    let e = load_error(
        &TETRA
            .replace("control_rate: 50.0", "control_rate: 10.0")
            .replace("LAW", ", controller: (gain: 4.2, law: Consensus())"),
    );
    assert!(
        e.contains("bad.ron:") && e.contains("fast error mode") && e.contains("help: use controller.gain < 4"),
        "{e}"
    );
}

/// `summary.json`'s `law`: which law flew, who chose it, its gain and its
/// parameters, for each way a law can be chosen.
#[test]
fn the_summary_names_the_law_that_flew_with_its_parameters() {
    let law_of = |r: &dronesim::RunReport| serde_json::to_value(&r.summary).unwrap()["law"].clone();
    let short = |extra: &str| tetra_for(0.2, extra);
    let aranda = law_of(&simulate(&short(", controller: (gain: 1.5)")));
    assert_eq!(
        aranda,
        serde_json::json!({"name": "aranda", "source": "world", "nominal_gain": 1.5, "parameters": {}})
    );
    let complete = law_of(&simulate(&short(", controller: (law: Distance())")));
    assert_eq!(complete["name"], "distance");
    assert_eq!(complete["parameters"], serde_json::json!({"graph": "complete"}));
    // The complete graph on the four robots and the target (agent 4) less
    // one edge: 9 edges, still rigid; given reversed, recorded as validated
    // (i < j, sorted).
    let mut edges: Vec<(usize, usize)> = (0..5).flat_map(|i| (i + 1..5).map(move |j| (i, j))).collect();
    edges.retain(|&e| e != (1, 3));
    let given = format!("{:?}", edges.iter().rev().map(|&(i, j)| (j, i)).collect::<Vec<_>>());
    let partial = law_of(&simulate(&short(&format!(
        ", controller: (law: Distance(graph: Edges({given})))"
    ))));
    let want: Vec<[usize; 2]> = edges.iter().map(|&(i, j)| [i, j]).collect();
    assert_eq!(partial["parameters"], serde_json::json!({ "graph": want }));
    for (frames, assume) in [("Global", false), ("Global", true), ("Local(seed: 4)", true)] {
        let s = short(&format!(
            ", controller: (frames: {frames}, law: Consensus(assume_common_frame: {assume}))"
        ));
        let c = law_of(&simulate(&s));
        assert_eq!(c["name"], "consensus");
        assert_eq!(c["source"], "world");
        assert_eq!(c["parameters"], serde_json::json!({ "assume_common_frame": assume }));
    }
    let s = short("");
    let user = law_of(&Simulation::with_law(&s, Box::new(Nan { after: 1e9 })).unwrap().finish());
    assert_eq!(
        user,
        serde_json::json!({"name": "nan", "source": "code", "nominal_gain": null, "parameters": {}})
    );
    let external = law_of(&Simulation::external(&s).unwrap().finish());
    assert_eq!(
        external,
        serde_json::json!({"name": "external", "source": "external", "nominal_gain": null, "parameters": {}})
    );
}

/// The models in `theory` are the world law's: a run flown by a law given
/// in code or by external commands reports no model, with the reason (a
/// law that holds every robot still printed "law (6)", rate 2.0 1/s, for a
/// γ that never moved; found by review).
#[test]
fn theory_is_null_with_a_reason_for_a_law_given_in_code_or_external_commands() {
    struct Still;
    impl ControlLaw for Still {
        fn name(&self) -> &str {
            "still"
        }
        fn commands(&mut self, _: &Observation, out: &mut [Vector3<f64>]) {
            out.iter_mut().for_each(|u| *u = Vector3::zeros());
        }
    }
    let s = tetra_for(1.0, "");
    let own = simulate(&s);
    assert!(own.summary.theory.gamma_rate.is_some());
    let coded = Simulation::with_law(&s, Box::new(Still)).unwrap().finish();
    assert_eq!(coded.summary.theory.gamma_rate, None);
    assert_eq!(coded.summary.theoretical_gamma_rate, None);
    let why = coded.summary.theory.reason.clone().unwrap();
    assert!(
        why.contains("flown by `still`") && why.contains("does not apply"),
        "{why}"
    );
    let ext = Simulation::external(&s).unwrap().finish();
    assert_eq!(ext.summary.theory.model, None);
    assert!(ext
        .summary
        .theory
        .reason
        .as_deref()
        .unwrap()
        .contains("commands set from outside"));
}

/// The paper's `Controller` assumes full knowledge: given in code to a
/// world with `comms` it is refused (it would place every robot it does
/// not know at its own position), pointing at the world's own law.
#[test]
fn the_papers_controller_in_code_is_refused_on_a_comms_world() {
    let s = scenario(&TETRA.replace("LAW", ", comms: (sensing_range: 2.5)"));
    let ctl = Controller::new(s.controller.clone(), s.law, s.offsets.clone());
    let e = match Simulation::with_law(&s, Box::new(ctl)) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted"),
    };
    assert!(
        e.contains("assumes every robot knows every other") && e.contains("Simulation::new"),
        "{e}"
    );
    assert!(Simulation::new(&s).finish().summary.comms.is_some());
}

/// The consensus law's closed forms (`theory::laws`, docs/theory.md
/// §"Classical laws") in the cases the tests above do not fly, each against
/// the run's fitted rate: continuous control with a target (ė = −K (L + I) e,
/// slowest eigenvalue 1: γ at 2K) and without one (the relative errors obey
/// L alone, λ₂ = M = 4 on the complete graph: γ at 2KM); and no rate, with
/// the reason, where the linear model does not hold (max_speed, sensing
/// noise, a moving target without feed-forward). K = 1.5 so that
/// 2K·λ, 2K/λ, 2 + Kλ and 2K + λ all differ.
#[test]
fn consensus_closed_forms_without_hold_and_without_target_and_none_where_they_fail() {
    let law = ", controller: (gain: 1.5, law: Consensus())";
    let mut with_target = tetra_for(4.0, law);
    with_target.control_stride = None;
    let no_target_src = TETRA
        .replace("target: Static((0.5, 0.0, 0.0))", "target: None")
        .replace("duration: 3.0", "duration: 1.5")
        .replace("LAW", law);
    let mut no_target = scenario(&no_target_src);
    no_target.control_stride = None;
    for (s, want) in [(&with_target, 2.0 * 1.5), (&no_target, 2.0 * 1.5 * 4.0)] {
        let r = simulate(s);
        let th = &r.summary.theory;
        assert_eq!(th.gamma_rate, Some(want), "{:?}", th.model);
        assert!(th.model.as_deref().unwrap().contains("continuous control, consensus"));
        // The tail (below 1e-2 γ₀, where the fast mode K(M + 1) has
        // decayed). Physics steps of 10 ms: the run is the hold at dt, whose
        // rate −2 ln(1 − Kλ dt)/dt is within 5 % of the continuous one here.
        let tail = r.summary.tail_gamma_rate.expect("a tail").rate;
        assert!((tail - want).abs() < 0.05 * want, "tail {tail}, theory {want}");
    }
    let mut fast = tetra_for(0.2, law);
    fast.controller.max_speed = Some(0.5);
    let mut noisy = tetra_for(0.2, law);
    noisy.sensing_noise = Some((0.01, 3));
    let moving = scenario(
        &TETRA
            .replace("duration: 3.0", "duration: 0.2")
            .replace(
                "target: Static((0.5, 0.0, 0.0))",
                "target: Sinusoid(center: (0.5, 0.0, 0.0), amplitude: (0.3, 0.0, 0.0), omega: (1.0, 0.0, 0.0))",
            )
            .replace("LAW", law),
    );
    for (s, why) in [
        (&fast, "max_speed or sensing noise"),
        (&noisy, "max_speed or sensing noise"),
        (&moving, "moving target without feed-forward"),
    ] {
        let th = simulate(s).summary.theory;
        assert_eq!(th.gamma_rate, None, "{why}");
        assert!(th.reason.as_deref().unwrap().contains(why), "{:?}", th.reason);
    }
}

/// A classical law on rigid bodies has no rate (`theory::laws`), but the
/// theory still reports how long the actuators were at a limit, as for the
/// paper's law: with K = 4 and robots 1.5–3 m from their places the tilt
/// cap is reached at the start, so both fractions are read from the run
/// and the tilt one is positive.
#[test]
fn a_classical_law_on_rigid_bodies_reports_the_saturation_without_a_rate() {
    for law in ["Distance()", "Consensus()"] {
        let s = scenario(
            &TETRA
                .replace("duration: 3.0, dt: 0.01", "duration: 0.5, dt: 0.002")
                .replace(
                    "LAW",
                    &format!(", dynamics: Rigid(vehicle: \"crazyflie\"), controller: (gain: 4.0, law: {law})"),
                ),
        );
        let th = simulate(&s).summary.theory;
        assert_eq!(th.gamma_rate, None, "{law}");
        let sat = th.saturation.unwrap_or_else(|| panic!("{law}: no saturation"));
        assert!(
            (0.0..=1.0).contains(&sat.rotor_fraction) && sat.tilt_fraction > 0.0 && sat.tilt_fraction <= 1.0,
            "{law}: {sat:?}"
        );
    }
}

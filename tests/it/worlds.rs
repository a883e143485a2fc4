//! Every shipped world validates and runs to completion.

use crate::common::*;

#[test]
fn every_world_runs() {
    let mut names: Vec<_> = std::fs::read_dir(repo().join("worlds"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    names.sort();
    assert!(names.len() >= 5);
    for path in names {
        let s = dronesim::scenario::Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let r = simulate(&s);
        assert_eq!(
            r.outcome,
            dronesim::sim::outcome::Outcome::Completed,
            "{}",
            path.display()
        );
        assert!(r.summary.gamma_final.is_finite());
        assert!(r.summary.gamma_final < r.summary.gamma_initial, "{}", path.display());
    }
}

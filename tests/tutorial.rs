//! The drone-inspection tutorial (examples/drone_inspection.rs) at its CI size: every step runs, and
//! what it reports holds together.

#[path = "../examples/drone_inspection.rs"]
mod tutorial;

use tutorial::{Size, run};

#[test]
fn the_tutorial_runs_end_to_end_at_the_ci_size() {
    let report = run(Size::Ci).expect("the tutorial runs");
    // The model written twice agrees with itself.
    assert!(report.checked_pairs > 20, "{}", report.checked_pairs);
    assert_eq!(report.findings, 0);
    // Bounds are ordered and within the reward range [r_p, 1].
    for s in &report.solves {
        assert!(s.lower <= s.upper + 1e-9 && s.lower >= -1.0 && s.upper <= 1.0 + 1e-9, "{s:?}");
    }
    // The base solve is at least as good as the greedy rule it starts from (within the pairing's
    // interval), and every value is an accuracy less penalties.
    let greedy = &report.rows[0];
    assert_eq!(greedy.diff, 0.0);
    let based = &report.rows[2];
    assert!(based.diff >= -based.diff_ci95 - 0.02, "{based:?}");
    for r in &report.rows {
        assert!(r.mean > 0.25 && r.mean <= 1.0, "better than guessing among four: {r:?}");
        assert!(r.ci95 > 0.0 && r.diff_ci95 >= 0.0, "{r:?}");
    }
    // The episode ends in a declaration or a refusal.
    let last = report.episode.last().expect("an episode was printed");
    assert!(last.contains("declare") || last.contains("Refused"), "{last}");
    // Save and reload: the same actions.
    assert!(report.reload_same_actions && report.reload_episodes > 0);
    assert!(report.policy_path.exists());
    // The export reads back to the same model.
    assert!(report.export_path.exists());
    assert!(report.export_states > 4 && report.export_observations >= 6, "{report:?}");
    assert!(report.export_read_back_difference < 1e-12, "{}", report.export_read_back_difference);
    std::fs::remove_dir_all(report.policy_path.parent().expect("a directory")).expect("cleaned up");
}

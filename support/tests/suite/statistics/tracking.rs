//! Tracking an integrand that changes: SPEC Example 1 whose techniques trade
//! places after `SWITCH_AT` samples (`misalloc_support::tracking`). With a
//! half-life of `H = 10⁴` samples, the mean `α` over 100 seeded runs is
//! within 0.02 of the rule's exact new `α` at `5H` samples after the switch;
//! without forgetting it is not. Bounds in standard errors of the mean over
//! the runs: "within" means every technique's `|mean − exact| + 3 SE ≤ 0.02`,
//! "not within" that some technique's `|mean − exact| − 3 SE > 0.02`.

use misalloc::{Rule, Strategy};
use misalloc_support::tracking::{self, Remembering, HALF_LIFE, SWITCH_AT};

const RUNS: u64 = 100;
const TOLERANCE: f64 = 0.02;
/// Seeds of their own.
const FIRST_SEED: u64 = 9000;

/// `(max_k |mean_k − exact_k| + 3 se_k, max_k |mean_k − exact_k| − 3 se_k)`.
fn bands(mean: &[f64; 3], se: &[f64; 3], exact: &[f64; 3]) -> (f64, f64) {
    let gaps: Vec<(f64, f64)> = (0..3).map(|k| ((mean[k] - exact[k]).abs(), 3.0 * se[k])).collect();
    (
        gaps.iter().map(|(g, s)| g + s).fold(0.0, f64::max),
        gaps.iter().map(|(g, s)| g - s).fold(f64::NEG_INFINITY, f64::max),
    )
}

/// `settled_before`: whether the strategy has learned the old α by the
/// switch (the rules have; `Strategy::Optimal`, from equal α, has not yet
/// at 10⁵ samples, so only the after-switch checks apply to it).
fn check(rule: impl Into<Strategy> + Copy + std::fmt::Debug, settled_before: bool) {
    let checkpoints = [SWITCH_AT, SWITCH_AT + 5 * HALF_LIFE];
    let before = tracking::exact_alpha(rule, false);
    let after = tracking::exact_alpha(rule, true);
    let forgetting = tracking::mean_alpha_path(rule, Remembering::HalfLife(HALF_LIFE), FIRST_SEED, RUNS, &checkpoints);
    let everything = tracking::mean_alpha_path(rule, Remembering::Everything, FIRST_SEED, RUNS, &checkpoints);
    // Before the switch both have learned the old α.
    for (name, path) in [("forgetting", &forgetting), ("everything", &everything)]
        .into_iter()
        .filter(|_| settled_before)
    {
        let (upper, _) = bands(&path[0].0, &path[0].1, &before);
        assert!(
            upper <= TOLERANCE,
            "{rule:?} {name} before the switch: {:?} vs {before:?}",
            path[0]
        );
    }
    let (upper, _) = bands(&forgetting[1].0, &forgetting[1].1, &after);
    assert!(
        upper <= TOLERANCE,
        "{rule:?} forgetting, 5H after the switch: {:?} vs {after:?} (+3 SE: {upper})",
        forgetting[1]
    );
    let (_, lower) = bands(&everything[1].0, &everything[1].1, &after);
    assert!(
        lower > TOLERANCE,
        "{rule:?} without forgetting, 5H after the switch: {:?} vs {after:?} (−3 SE: {lower})",
        everything[1]
    );
}

#[test]
fn forgetting_tracks_a_switch_under_meq() {
    check(Rule::MEq, true);
}

#[test]
fn forgetting_tracks_a_switch_under_inverse_variance() {
    check(Rule::InverseVariance, true);
}

#[test]
fn forgetting_tracks_a_switch_under_optimal() {
    check(Strategy::Optimal, false);
}

/// An `f32` and an `f64` state with forgetting on the same stream stay
/// within `10⁻³` in `α` (the long run, `10⁸` samples, is the paper demo's;
/// here `2·10⁶`), and the last frame's `f32` estimate is within 4 of its
/// standard errors of `μ` (a seeded draw of a z-score).
#[test]
fn forgetting_f32_follows_f64() {
    let report = tracking::f32_against_f64(Rule::MEq, 2_000_000, 1 << 18, 11);
    assert!(report.max_alpha_difference <= 1e-3, "{report:?}");
    let mu = misalloc_support::spec::Example::One.mu();
    let z = (f64::from(report.frame_f32.value) - mu) / f64::from(report.frame_f32.standard_error);
    assert!(z.abs() <= 4.0, "z = {z}: {report:?}");
}

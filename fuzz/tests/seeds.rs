//! The committed seeds are the ones `misalloc_fuzz::seeds` describes, decode to
//! the values written there, and run clean through every target's checks.
//! Also replays any input saved under `regressions/<target>/`.

use arbitrary::{Arbitrary, Unstructured};
use misalloc_fuzz::seeds;
use std::path::Path;

fn debug_of(target: &str, bytes: &[u8]) -> String {
    fn d<'a, T: Arbitrary<'a> + std::fmt::Debug>(bytes: &'a [u8]) -> String {
        format!("{:?}", T::arbitrary_take_rest(Unstructured::new(bytes)).unwrap())
    }
    match target {
        "ops" => d::<misalloc_fuzz::ops::OpsInput>(bytes),
        "rules" => d::<misalloc_fuzz::rules::RulesInput>(bytes),
        "estimate" => d::<misalloc_fuzz::estimate::EstimateInput>(bytes),
        "mixture" => d::<misalloc_fuzz::mixture::MixtureInput>(bytes),
        "moments" => d::<misalloc_fuzz::moments::MomentsInput>(bytes),
        "ops_f32" => d::<misalloc_fuzz::ops::OpsInput<f32>>(bytes),
        "rules_f32" => d::<misalloc_fuzz::rules::RulesInput<f32>>(bytes),
        "estimate_f32" => d::<misalloc_fuzz::estimate::EstimateInput<f32>>(bytes),
        "mixture_f32" => d::<misalloc_fuzz::mixture::MixtureInput<f32>>(bytes),
        "moments_f32" => d::<misalloc_fuzz::moments::MomentsInput<f32>>(bytes),
        "control_variates" => d::<misalloc_fuzz::control_variates::ControlVariatesInput>(bytes),
        "control_variates_f32" => d::<misalloc_fuzz::control_variates::ControlVariatesInput<f32>>(bytes),
        "c_api" => d::<misalloc_fuzz::c_api::CApiInput>(bytes),
        "forgetting" => d::<misalloc_fuzz::forgetting::ForgettingInput>(bytes),
        "forgetting_f32" => d::<misalloc_fuzz::forgetting::ForgettingInput<f32>>(bytes),
        "checkpoint" => d::<misalloc_fuzz::checkpoint::CheckpointInput>(bytes),
        "checkpoint_f32" => d::<misalloc_fuzz::checkpoint::CheckpointInput<f32>>(bytes),
        t => panic!("unknown target {t}"),
    }
}

#[test]
fn seeds_decode_to_what_they_describe() {
    for (target, name, bytes, debug) in seeds::all() {
        assert_eq!(debug_of(target, &bytes), debug, "{target}/{name}");
    }
}

#[test]
fn committed_seeds_are_current() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("seeds");
    let mut expected = 0;
    for (target, name, bytes, _) in seeds::all() {
        let file = root.join(target).join(name);
        let committed = std::fs::read(&file)
            .unwrap_or_else(|e| panic!("{}: {e} (run `cargo run --example gen_seeds`)", file.display()));
        assert_eq!(
            committed, bytes,
            "{target}/{name} is stale: run `cargo run --example gen_seeds`"
        );
        expected += 1;
    }
    let on_disk: usize = seeds::TARGETS
        .iter()
        .map(|t| std::fs::read_dir(root.join(t)).map_or(0, |d| d.count()))
        .sum();
    assert_eq!(
        on_disk, expected,
        "seeds/ holds files that seeds::all() does not describe"
    );
}

#[test]
fn seeds_run_clean() {
    for (target, name, bytes, _) in seeds::all() {
        println!("{target}/{name}");
        seeds::run(target, &bytes);
    }
}

#[test]
fn regression_inputs_run_clean() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("regressions");
    for target in seeds::TARGETS {
        let Ok(dir) = std::fs::read_dir(root.join(target)) else {
            continue;
        };
        for entry in dir {
            let path = entry.unwrap().path();
            println!("{}", path.display());
            seeds::run(target, &std::fs::read(&path).unwrap());
        }
    }
}

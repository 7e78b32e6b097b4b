//! The hand-picked seed inputs of every target, as Rust values.
//!
//! `cargo run --example gen_seeds` (in `fuzz/`) writes them to
//! `fuzz/seeds/<target>/<name>`; `cargo test` (in `fuzz/`) checks that the
//! committed files are exactly these and that each one runs clean.

use crate::c_api::CApiInput;
use crate::checkpoint::CheckpointInput;
use crate::control_variates::ControlVariatesInput;
use crate::estimate::{EstimateInput, Step};
use crate::float::{lit, FuzzFloat};
use crate::forgetting::ForgettingInput;
use crate::mixture::MixtureInput;
use crate::moments::MomentsInput;
use crate::ops::{ConfigIn, MergeKind, Op, OpsInput, Who};
use crate::rules::RulesInput;
use misalloc::{CoMoments, Estimate, Rule, TechniqueMoments, MAX_ABS};

/// A seed: target, file name, bytes, and the `Debug` form of the input the
/// bytes must decode to.
pub type Seed = (&'static str, &'static str, Vec<u8>, String);

/// An input type of a target.
pub trait Input: core::fmt::Debug {
    /// The bytes that decode to it.
    fn encode(&self) -> Vec<u8>;
}

macro_rules! input {
    ($($t:ty),*) => {$(
        impl Input for $t {
            fn encode(&self) -> Vec<u8> {
                <$t>::encode(self)
            }
        }
    )*};
}
input!(CApiInput);
input!(
    OpsInput,
    RulesInput,
    EstimateInput,
    MixtureInput,
    MomentsInput,
    ControlVariatesInput,
    ForgettingInput,
    CheckpointInput
);
input!(
    OpsInput<f32>,
    RulesInput<f32>,
    EstimateInput<f32>,
    MixtureInput<f32>,
    MomentsInput<f32>,
    ControlVariatesInput<f32>,
    ForgettingInput<f32>,
    CheckpointInput<f32>
);

fn seed(target: &'static str, name: &'static str, input: impl Input) -> Seed {
    (target, name, Input::encode(&input), format!("{input:?}"))
}

const NAN: f64 = f64::NAN;
const INF: f64 = f64::INFINITY;
const SUB: f64 = 5e-324;

fn pad(x: &[f64]) -> [f64; 8] {
    let mut out = [0.0; 8];
    out[..x.len()].copy_from_slice(x);
    out
}

fn config(rule: impl Into<misalloc::Strategy>, costs: &[f64], floor: f64, warmup: u64) -> ConfigIn {
    ConfigIn {
        rule: rule.into(),
        costs: pad(costs),
        floor,
        warmup,
    }
}

fn rec(who: Who, technique: usize, f: f64, pdfs: &[f64]) -> Op {
    Op::Record {
        who,
        technique,
        f,
        pdfs: pad(pdfs),
    }
}

fn sim(who: Who, seed: u64, count: u8, integrand: u8, scale: f64) -> Op {
    Op::Simulate {
        who,
        seed,
        count,
        integrand,
        scale,
    }
}

/// Every query operation once, on main.
fn queries() -> Vec<Op> {
    vec![
        Op::Select(0.0),
        Op::Select(0.5),
        Op::Select(1.0 - f64::EPSILON / 2.0),
        Op::Select(1.0),
        Op::Select(-1.0),
        Op::Select(NAN),
        Op::Select(INF),
        Op::SelectRng(0),
        Op::SelectRng(u64::MAX),
        Op::SampleBudget { budget: 0, min: 0 },
        Op::SampleBudget { budget: 7, min: 2 },
        Op::SampleBudget { budget: 100, min: 40 },
        Op::SampleBudget {
            budget: u32::MAX,
            min: 1,
        },
        Op::CostBudget(0.0),
        Op::CostBudget(100.0),
        Op::CostBudget(-1.0),
        Op::CostBudget(NAN),
        Op::CostBudget(INF),
        Op::CostBudget(1e300),
        Op::Sequence(255),
    ]
}

fn ops_seeds() -> Vec<Seed> {
    use Who::{Main, Other};
    let spec = config(Rule::MEq, &[1.0, 6.24, 3.28], 0.01, 2);
    let mut adaptive = vec![
        sim(Main, 1, 200, 2, 1.0),
        Op::Update(Main),
        sim(Other, 2, 100, 2, 1.0),
        Op::Merge(MergeKind::MainFromOther),
        Op::Update(Main),
    ];
    adaptive.extend(queries());
    let invalid_samples = vec![
        rec(Main, 0, NAN, &[1.0, 1.0]),
        rec(Main, 0, INF, &[1.0, 1.0]),
        rec(Main, 0, 1.0, &[INF, 1.0]),
        rec(Main, 0, 1.0, &[1.0, NAN]),
        rec(Main, 0, 1.0, &[1.0, -1.0]),
        rec(Main, 0, 1.0, &[-0.0, 0.0]),
        rec(Main, 1, 1.0, &[1.0, 0.0]),
        rec(Main, 0, 1.0, &[SUB, 0.0]),
        rec(Main, 0, MAX_ABS, &[0.5, 0.5]),
        rec(Main, 0, f64::MAX, &[1.0, 1.0]),
        rec(Main, 0, 1.0, &[f64::MAX, f64::MAX]),
        rec(Main, 128, 1.0, &[1.0, 1.0]),
        rec(Main, usize::MAX, 1.0, &[1.0, 1.0]),
        Op::Learn {
            who: Main,
            technique: 1,
            f: -0.0,
            pdfs: pad(&[0.0, 1.0]),
        },
        Op::RecordBatch {
            technique: 0,
            f: 1.0,
            pdfs: pad(&[1.0, NAN]),
        },
        Op::BatchRecord {
            technique: 0,
            f: 1.0,
            pdfs: pad(&[-1.0, 1.0]),
        },
    ];
    let n1: Vec<Op> = [
        rec(Main, 0, 1.0, &[1.0]),
        rec(Main, 0, 3.0, &[0.5]),
        Op::Learn {
            who: Main,
            technique: 0,
            f: -2.0,
            pdfs: pad(&[2.0]),
        },
        Op::Update(Main),
        Op::PlanBatch { budget: 3, min: 1 },
        Op::RecordBatch {
            technique: 0,
            f: 1.0,
            pdfs: pad(&[1.0]),
        },
        Op::BatchRecord {
            technique: 0,
            f: 2.0,
            pdfs: pad(&[1.0]),
        },
        Op::BatchRecord {
            technique: 0,
            f: 3.0,
            pdfs: pad(&[1.0]),
        },
        Op::BatchRecord {
            technique: 0,
            f: 4.0,
            pdfs: pad(&[1.0]),
        },
        Op::Freeze(Main),
        Op::Update(Main),
        Op::Unfreeze(Main),
        Op::Merge(MergeKind::MainFromItself),
        Op::Reset(Other),
    ]
    .into_iter()
    .chain(queries())
    .collect();
    let zero = vec![
        sim(Main, 3, 64, 0, 1.0),
        Op::Update(Main),
        sim(Other, 4, 64, 1, 0.0),
        Op::Update(Other),
    ];
    let doubling: Vec<Op> = [sim(Main, 5, 40, 5, 1.0), Op::Freeze(Main), Op::Update(Main)]
        .into_iter()
        .chain((0..70).map(|_| Op::Merge(MergeKind::MainFromItself)))
        .chain([
            Op::Unfreeze(Main),
            Op::Update(Main),
            rec(Main, 0, 1.0, &[1.0, 1.0, 1.0]),
        ])
        .collect();
    let batch = vec![
        sim(Main, 6, 40, 2, 1.0),
        Op::Update(Main),
        Op::PlanBatch { budget: 6, min: 1 },
        Op::RecordBatch {
            technique: 0,
            f: 0.5,
            pdfs: pad(&[1.0, 1.0, 0.5]),
        },
        Op::RecordBatch {
            technique: 0,
            f: 0.25,
            pdfs: pad(&[1.0, 0.5, 0.25]),
        },
        Op::RecordBatch {
            technique: 1,
            f: 0.75,
            pdfs: pad(&[1.0, 1.5, 2.0]),
        },
        Op::RecordBatch {
            technique: 2,
            f: 1.0,
            pdfs: pad(&[1.0, 2.0, 3.0]),
        },
        Op::RecordBatch {
            technique: 2,
            f: 1.0,
            pdfs: pad(&[1.0, 2.0, 3.0]),
        },
        Op::RecordBatch {
            technique: 2,
            f: 1.0,
            pdfs: pad(&[1.0, 2.0, 3.0]),
        },
        Op::RecordBatch {
            technique: 2,
            f: 1.0,
            pdfs: pad(&[1.0, 2.0, 3.0]),
        },
    ];
    let heavy = vec![
        sim(Main, 7, 255, 3, 1.0),
        sim(Main, 8, 255, 3, 1e150),
        sim(Other, 9, 255, 7, 1.0),
        Op::Merge(MergeKind::OtherFromMain),
        Op::Update(Other),
    ];
    let constant = vec![sim(Main, 10, 128, 1, 1.0), Op::Update(Main), Op::Select(0.999)];
    vec![
        seed(
            "ops",
            "spec_costs_meq_n3",
            OpsInput {
                n: 3,
                main: spec,
                other: spec,
                ops: adaptive,
            },
        ),
        seed(
            "ops",
            "invalid_samples_n2",
            OpsInput {
                n: 2,
                main: config(Rule::InverseVariance, &[1.0, 1.0], 0.0, 2),
                other: config(Rule::Equal, &[1.0, 1.0], 0.5, 2),
                ops: invalid_samples,
            },
        ),
        seed(
            "ops",
            "invalid_configs_n8",
            OpsInput {
                n: 8,
                main: config(Rule::SigmaEq, &[1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0], 0.0, 2),
                other: config(Rule::MEqEfficient, &[1.0; 8], 0.125_000_000_000_000_03, 0),
                ops: vec![sim(Main, 11, 200, 4, 1.0), Op::Update(Main), Op::Reset(Main)],
            },
        ),
        seed(
            "ops",
            "every_op_n1",
            OpsInput {
                n: 1,
                main: config(Rule::InverseSecondMoment, &[2.0], 1.0, 2),
                other: config(Rule::Equal, &[1.0], 0.0, u64::MAX),
                ops: n1,
            },
        ),
        seed(
            "ops",
            "zero_and_constant_integrands_n2",
            OpsInput {
                n: 2,
                main: config(Rule::MEqEfficient, &[1.0, 3.0], 0.0, 2),
                other: config(Rule::InverseVariance, &[SUB, 1.0], 0.0, 2),
                ops: zero,
            },
        ),
        seed(
            "ops",
            "self_merge_overflow_n3",
            OpsInput {
                n: 3,
                main: config(Rule::SigmaEq, &[1.0, 1.0, 1.0], 0.0, 2),
                other: config(Rule::SigmaEq, &[1.0, 1.0, 1.0], 0.0, 2),
                ops: doubling,
            },
        ),
        seed(
            "ops",
            "batch_quota_n3",
            OpsInput {
                n: 3,
                main: config(Rule::MEq, &[1.0, 1.0, 1.0], 0.1, 4),
                other: config(Rule::MEq, &[1.0, 1.0, 1.0], 0.1, 4),
                ops: batch,
            },
        ),
        seed(
            "ops",
            "heavy_tail_n8",
            OpsInput {
                n: 8,
                main: config(
                    Rule::InverseSecondMoment,
                    &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0],
                    0.0125,
                    8,
                ),
                other: config(Rule::InverseVariance, &[f64::MAX; 8], 0.0, 2),
                ops: heavy,
            },
        ),
        seed(
            "ops",
            "constant_integrand_n2",
            OpsInput {
                n: 2,
                main: config(Rule::InverseVariance, &[1.0, 1.0], 0.0, 2),
                other: config(Rule::InverseVariance, &[1.0, 1.0], 0.0, 2),
                ops: constant,
            },
        ),
    ]
}

/// SPEC §6 Example 1 and 3 moments (μ_i = μ).
fn spec_moments(example: u8) -> [TechniqueMoments; 8] {
    let rows: [[f64; 5]; 3] = if example == 1 {
        [
            [3.507541, 1.810303, 3.947156, 132.5100, 26.67594],
            [3.793457, 1.682196, 4.149710, 129.3411, 23.50702],
            [2.986572, 1.901093, 3.540306, 216.8990, 111.0649],
        ]
    } else {
        [
            [5.288590, 1.211017, 5.425472, 243.5322, 4.099631],
            [5.749447, 1.051310, 5.844775, 274.7604, 35.32785],
            [4.435571, 0.9953607, 4.545880, INF, INF],
        ]
    };
    let mu = if example == 1 { 10.28757 } else { 15.47361 };
    let mut out = [TechniqueMoments::default(); 8];
    for (m, r) in out.iter_mut().zip(rows) {
        *m = TechniqueMoments {
            mu_eq: r[0],
            sigma_eq: r[1],
            m_eq: r[2],
            mu,
            second_moment: r[3],
            variance: r[4],
        };
    }
    out
}

fn moments(rows: &[[f64; 6]]) -> [TechniqueMoments; 8] {
    let mut out = [TechniqueMoments::default(); 8];
    for (m, r) in out.iter_mut().zip(rows) {
        *m = TechniqueMoments {
            mu_eq: r[0],
            sigma_eq: r[1],
            m_eq: r[2],
            mu: r[3],
            second_moment: r[4],
            variance: r[5],
        };
    }
    out
}

fn rules_seeds() -> Vec<Seed> {
    let r = |n, floor, costs: &[f64], moments, f_scale, cost_scale, swap| RulesInput {
        n,
        floor,
        costs: pad(costs),
        moments,
        f_scale,
        cost_scale,
        swap,
    };
    let spec_costs = [1.0, 6.24, 3.28];
    let one = [1.0; 6];
    let mixed = moments(&[
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        one,
        [1e-300, 1e-300, 1e-300, 1e-300, 1e-300, 1e-300],
        [1e300, 1e300, 1e300, 1e300, f64::MAX, f64::MAX],
        [-1.0, SUB, SUB, -1.0, SUB, SUB],
        [MAX_ABS, MAX_ABS, MAX_ABS, MAX_ABS, INF, INF],
        [2.0, 0.5, 3.0, 2.0, 9.0, 5.0],
        [0.25, 0.125, 0.5, 0.25, 0.75, 0.5],
    ]);
    vec![
        seed(
            "rules",
            "spec_example_1_costs",
            r(3, 0.0, &spec_costs, spec_moments(1), 140, 120, 8),
        ),
        seed(
            "rules",
            "spec_example_3_infinite",
            r(3, 0.01, &[1.0; 3], spec_moments(3), 100, 130, 17),
        ),
        seed(
            "rules",
            "all_zero_moments",
            r(2, 0.0, &[1.0, 1.0], moments(&[[0.0; 6], [0.0; 6]]), 129, 127, 8),
        ),
        seed(
            "rules",
            "nan_moment",
            r(2, 0.25, &[1.0, 2.0], moments(&[one, [NAN; 6]]), 128, 128, 8),
        ),
        seed(
            "rules",
            "negative_moment",
            r(3, 0.0, &[1.0; 3], moments(&[one, one, [-1.0; 6]]), 128, 128, 9),
        ),
        seed("rules", "floor_one_n1", r(1, 1.0, &[1.0], moments(&[one]), 200, 50, 0)),
        seed(
            "rules",
            "floor_above_limit_n2",
            r(
                2,
                0.500_000_000_000_000_1,
                &[1.0, 1.0],
                moments(&[one, one]),
                128,
                128,
                8,
            ),
        ),
        seed(
            "rules",
            "subnormal_and_huge_costs",
            r(2, 0.0, &[SUB, f64::MAX], moments(&[one, one]), 128, 128, 8),
        ),
        seed(
            "rules",
            "mixed_extremes_n8",
            r(
                8,
                0.0125,
                &[1.0, 2.0, SUB, f64::MAX, 1e-300, 1e300, 0.5, 3.0],
                mixed,
                60,
                190,
                0x39,
            ),
        ),
        seed(
            "rules",
            "infinite_cost",
            r(2, 0.0, &[INF, 1.0], moments(&[one, one]), 128, 128, 8),
        ),
    ]
}

fn estimate_seeds() -> Vec<Seed> {
    let est = |value, standard_error, samples| {
        Step::Add(Estimate {
            value,
            standard_error,
            samples,
        })
    };
    let sample = |technique, f, pdfs: &[f64]| Step::Sample {
        technique,
        f,
        pdfs: pad(pdfs),
    };
    let plan = |p: &[u32]| {
        let mut out = [0u32; 8];
        out[..p.len()].copy_from_slice(p);
        out
    };
    let doc_batch = vec![
        sample(0, 0.5, &[1.0, 1.0]),
        sample(1, 0.25, &[1.0, 0.5]),
        Step::Flush(plan(&[2, 2])),
        sample(0, 0.5, &[1.0, 1.0]),
        sample(0, 0.75, &[1.0, 1.5]),
        sample(1, 0.25, &[1.0, 0.5]),
        sample(1, 0.9, &[1.0, 1.8]),
        Step::Flush(plan(&[1, 1])),
        Step::AddOneSample,
        Step::Merge(false),
        Step::Merge(true),
    ];
    let bad_estimates = vec![
        est(1.0, 0.2, 100),
        est(4.0, 0.1, 300),
        est(NAN, 1.0, 1),
        est(INF, 1.0, 1),
        est(1.0, NAN, 1),
        est(1.0, -1.0, 1),
        est(1.0, 1.0, 0),
        est(1.0, INF, 1),
        est(-0.0, 0.0, 1),
        est(f64::MAX, 0.0, 2),
        est(1e300, 1e300, u64::MAX),
        est(1.0, 1.0, u64::MAX),
        Step::Merge(true),
        Step::Merge(false),
    ];
    let samples_edge = vec![
        sample(0, 1.0, &[1.0, 0.0, 0.0]),
        sample(1, 1.0, &[0.0, 1.0, 0.0]),
        sample(2, MAX_ABS, &[0.0, 0.0, 1.0]),
        sample(2, 1.0, &[0.0, 0.0, SUB]),
        sample(0, -3.0, &[2.0, 1.0, 0.5]),
        sample(1, 0.0, &[2.0, 1.0, 0.5]),
        sample(200, 1.0, &[1.0, 1.0, 1.0]),
        Step::Flush(plan(&[1, 1, 1])),
        Step::AddOneSample,
    ];
    vec![
        seed(
            "estimate",
            "batch_doc_example_n2",
            EstimateInput {
                n: 2,
                weights: pad(&[1.0, 1.0]),
                floor: 0.0,
                rule: Rule::MEq.into(),
                plan: plan(&[1, 1]),
                steps: doc_batch,
            },
        ),
        seed(
            "estimate",
            "running_estimate_edges_n1",
            EstimateInput {
                n: 1,
                weights: pad(&[1.0]),
                floor: 0.0,
                rule: Rule::Equal.into(),
                plan: plan(&[0]),
                steps: bad_estimates,
            },
        ),
        seed(
            "estimate",
            "zero_weight_technique_n3",
            EstimateInput {
                n: 3,
                weights: pad(&[1.0, 1.0, 0.0]),
                floor: 0.0,
                rule: Rule::InverseSecondMoment.into(),
                plan: plan(&[1, 1, 2]),
                steps: samples_edge,
            },
        ),
    ]
}

fn mixture_seeds() -> Vec<Seed> {
    let m = |n, weights: &[f64], floor, costs: &[f64], budget, min, cost_budget, steps, draws: &[(f64, u64)]| {
        MixtureInput {
            n,
            weights: pad(weights),
            floor,
            costs: pad(costs),
            budget,
            min,
            cost_budget,
            steps,
            draws: draws.to_vec(),
        }
    };
    let us = [
        (0.0, 0),
        (0.5, 1 << 63),
        (1.0, u64::MAX),
        (NAN, 0x7ff),
        (-1.0, 0x800),
        (1.0 - f64::EPSILON / 2.0, 1 << 11),
    ];
    vec![
        seed(
            "mixture",
            "doc_example_n3",
            m(3, &[0.5, 0.3, 0.2], 0.0, &[1.0, 2.0, 3.0], 7, 2, 100.0, 64, &us),
        ),
        seed(
            "mixture",
            "zero_weight_n3",
            m(3, &[0.5, 0.0, 0.5], 0.0, &[1.0, 1.0, 1.0], 10, 0, 10.0, 1020, &us),
        ),
        seed(
            "mixture",
            "subnormal_weights_n2",
            m(2, &[SUB, 1.0], 0.5, &[SUB, SUB], 255, 1, 0.0, 256, &us),
        ),
        seed(
            "mixture",
            "huge_weights_n8",
            m(
                8,
                &[f64::MAX; 8],
                0.125,
                &[f64::MAX; 8],
                u32::MAX,
                100,
                f64::MAX,
                512,
                &us,
            ),
        ),
        seed(
            "mixture",
            "invalid_weights_n2",
            m(2, &[NAN, 1.0], -0.0, &[1.0, 0.0], 5, 5, -0.0, 8, &us),
        ),
        seed(
            "mixture",
            "thirds_floor_n3",
            m(
                3,
                &[1.0, 1.0, 1.0],
                1.0 / 3.0,
                &[1.0, 6.24, 3.28],
                100,
                34,
                1e9,
                1020,
                &us,
            ),
        ),
        seed(
            "mixture",
            "cost_budget_remainders_n2",
            m(2, &[1.0, 1.0], 0.0, &[1.0, 100.0], 3, 0, 150.0, 16, &us),
        ),
    ]
}

fn moments_seeds() -> Vec<Seed> {
    let s = |values: Vec<(f64, f64, u8)>| MomentsInput { values };
    vec![
        seed(
            "moments",
            "doc_example",
            s(vec![(1.0, 1.0, 0), (2.0, 2.0, 1), (4.0, 4.0, 2)]),
        ),
        seed(
            "moments",
            "extremes",
            s(vec![
                (MAX_ABS, 1.0, 0),
                (-MAX_ABS, 1.0, 1),
                (MAX_ABS, -MAX_ABS, 2),
                (NAN, 0.0, 3),
                (INF, 1.0, 0),
                (SUB, -SUB, 1),
                (f64::MAX, 0.0, 2),
                (-0.0, 0.0, 3),
            ]),
        ),
        seed(
            "moments",
            "large_mean_small_spread",
            s((0..64)
                .map(|k| (1e15 + f64::from(k) * 0.125, 1e-300 * f64::from(k), (k % 4) as u8))
                .collect()),
        ),
        seed(
            "moments",
            "alternating_signs",
            s((0..128)
                .map(|k| (if k % 2 == 0 { 1e150 } else { -1e150 }, f64::from(k), (k / 32) as u8))
                .collect()),
        ),
    ]
}

// ---------------------------------------------------------------------------
// f32 seeds: the same kinds of input at f32's own limits (2^62 = MAX_ABS,
// f32::MAX, subnormals from 1.4e-45, fl(1/3) > 1/3, 2^24 and u32::MAX counts).
// ---------------------------------------------------------------------------

const NAN32: f32 = f32::NAN;
const INF32: f32 = f32::INFINITY;
/// The smallest positive f32, 1.4e-45.
const SUB32: f32 = f32::from_bits(1);
/// `2^62`.
const MAX_ABS32: f32 = <f32 as misalloc::Float>::MAX_ABS;
/// `2^-140`: subnormal, but a third of it is not zero.
const SMALL_SUB32: f32 = f32::from_bits(1 << 9);
/// The largest f32 below 1/3: the largest valid floor for N = 3.
const BELOW_THIRD32: f32 = f32::from_bits((1.0f32 / 3.0).to_bits() - 1);

fn pad32(x: &[f32]) -> [f32; 8] {
    let mut out = [0.0; 8];
    out[..x.len()].copy_from_slice(x);
    out
}

fn config32(rule: impl Into<misalloc::Strategy>, costs: &[f32], floor: f32, warmup: u64) -> ConfigIn<f32> {
    ConfigIn {
        rule: rule.into(),
        costs: pad32(costs),
        floor,
        warmup,
    }
}

fn rec32(who: Who, technique: usize, f: f32, pdfs: &[f32]) -> Op<f32> {
    Op::Record {
        who,
        technique,
        f,
        pdfs: pad32(pdfs),
    }
}

fn sim32(who: Who, seed: u64, count: u8, integrand: u8, scale: f32) -> Op<f32> {
    Op::Simulate {
        who,
        seed,
        count,
        integrand,
        scale,
    }
}

/// Every query operation once, on main, with f32 arguments.
fn queries32() -> Vec<Op<f32>> {
    vec![
        Op::Select(0.0),
        Op::Select(0.5),
        Op::Select(1.0 - f32::EPSILON / 2.0),
        Op::Select(1.0),
        Op::Select(-1.0),
        Op::Select(NAN32),
        Op::Select(INF32),
        Op::SelectRng(0),
        Op::SelectRng(u64::MAX),
        Op::SampleBudget { budget: 0, min: 0 },
        Op::SampleBudget { budget: 7, min: 2 },
        Op::SampleBudget { budget: 100, min: 40 },
        Op::SampleBudget {
            budget: (1 << 24) - 1,
            min: 1,
        },
        Op::CostBudget(0.0),
        Op::CostBudget(100.0),
        Op::CostBudget(-1.0),
        Op::CostBudget(NAN32),
        Op::CostBudget(INF32),
        Op::CostBudget(1e30),
        Op::CostBudget(f32::MAX),
        Op::Sequence(255),
    ]
}

fn ops_seeds_f32() -> Vec<Seed> {
    use Who::{Main, Other};
    let spec = config32(Rule::MEq, &[1.0, 6.24, 3.28], 0.01, 2);
    let mut adaptive = vec![
        sim32(Main, 1, 200, 2, 1.0),
        Op::Update(Main),
        sim32(Other, 2, 100, 2, 1.0),
        Op::Merge(MergeKind::MainFromOther),
        Op::Update(Main),
    ];
    adaptive.extend(queries32());
    let invalid_samples = vec![
        rec32(Main, 0, NAN32, &[1.0, 1.0]),
        rec32(Main, 0, INF32, &[1.0, 1.0]),
        rec32(Main, 0, 1.0, &[INF32, 1.0]),
        rec32(Main, 0, 1.0, &[1.0, NAN32]),
        rec32(Main, 0, 1.0, &[1.0, -1.0]),
        rec32(Main, 0, 1.0, &[-0.0, 0.0]),
        rec32(Main, 1, 1.0, &[1.0, 0.0]),
        rec32(Main, 0, 1.0, &[SUB32, 0.0]),
        rec32(Main, 0, MAX_ABS32, &[0.5, 0.5]),
        rec32(Main, 0, MAX_ABS32, &[1.0, 0.0]),
        rec32(Main, 0, f32::MAX, &[1.0, 1.0]),
        rec32(Main, 0, 1.0, &[f32::MAX, f32::MAX]),
        rec32(Main, 128, 1.0, &[1.0, 1.0]),
        rec32(Main, usize::MAX, 1.0, &[1.0, 1.0]),
        Op::Learn {
            who: Main,
            technique: 1,
            f: -0.0,
            pdfs: pad32(&[0.0, 1.0]),
        },
        Op::RecordBatch {
            technique: 0,
            f: 1.0,
            pdfs: pad32(&[1.0, NAN32]),
        },
        Op::BatchRecord {
            technique: 0,
            f: 1.0,
            pdfs: pad32(&[-1.0, 1.0]),
        },
    ];
    // Subnormal pdfs whose mixture density is subnormal but not zero, with
    // integrand values small enough that f/p stays within MAX_ABS.
    let subnormal = vec![
        rec32(Main, 0, 1e-30, &[SMALL_SUB32, SMALL_SUB32, SMALL_SUB32]),
        rec32(Main, 1, -1e-30, &[0.0, SMALL_SUB32, 0.0]),
        rec32(Main, 2, 0.0, &[SMALL_SUB32, 0.0, SMALL_SUB32]),
        rec32(Main, 0, 1e-27, &[f32::MIN_POSITIVE, SMALL_SUB32, 0.0]),
        Op::Learn {
            who: Main,
            technique: 2,
            f: 1e-30,
            pdfs: pad32(&[0.0, 0.0, SMALL_SUB32]),
        },
        Op::PlanBatch { budget: 3, min: 1 },
        Op::RecordBatch {
            technique: 0,
            f: 1e-30,
            pdfs: pad32(&[SMALL_SUB32, SMALL_SUB32, SMALL_SUB32]),
        },
        Op::BatchRecord {
            technique: 1,
            f: 1e-30,
            pdfs: pad32(&[SMALL_SUB32, SMALL_SUB32, SMALL_SUB32]),
        },
        Op::BatchRecord {
            technique: 2,
            f: 1e-30,
            pdfs: pad32(&[SMALL_SUB32, SMALL_SUB32, SMALL_SUB32]),
        },
        sim32(Other, 12, 64, 7, 1.0),
        Op::Merge(MergeKind::MainFromOther),
    ];
    let doubling: Vec<Op<f32>> = [sim32(Main, 5, 40, 5, 1.0), Op::Freeze(Main), Op::Update(Main)]
        .into_iter()
        .chain((0..40).map(|_| Op::Merge(MergeKind::MainFromItself)))
        .chain([
            Op::Unfreeze(Main),
            Op::Update(Main),
            rec32(Main, 0, 1.0, &[1.0, 1.0, 1.0]),
            Op::Update(Main),
        ])
        .collect();
    let huge = vec![
        sim32(Main, 7, 255, 3, 1.0),
        sim32(Main, 8, 255, 2, 1e18),
        sim32(Other, 9, 255, 5, -4e18),
        Op::Merge(MergeKind::OtherFromMain),
        Op::Update(Other),
        rec32(Main, 1, 4e18, &[1.0, 1.0]),
        rec32(Main, 1, 1e18, &[0.25, 0.25]),
    ];
    let counts = vec![
        sim32(Main, 13, 64, 2, 1.0),
        Op::Update(Main),
        Op::SampleBudget {
            budget: (1 << 24) - 1,
            min: 0,
        },
        Op::SampleBudget {
            budget: 1 << 24,
            min: 0,
        },
        Op::SampleBudget {
            budget: 100_000_007,
            min: 0,
        },
        Op::SampleBudget {
            budget: u32::MAX,
            min: u32::MAX / 3,
        },
        Op::PlanBatch {
            budget: (1 << 24) - 1,
            min: 1,
        },
        Op::CostBudget(4e9),
        Op::CostBudget(1.6e7),
    ];
    let batch = vec![
        sim32(Main, 6, 40, 2, 1.0),
        Op::Update(Main),
        Op::PlanBatch { budget: 4, min: 1 },
        Op::RecordBatch {
            technique: 0,
            f: 1e30,
            pdfs: pad32(&[1e20, 1e20, 1e20]),
        },
        Op::RecordBatch {
            technique: 1,
            f: 0.75,
            pdfs: pad32(&[1.0, 1.5, 2.0]),
        },
        Op::RecordBatch {
            technique: 2,
            f: -1e30,
            pdfs: pad32(&[f32::MAX / 16.0, 1.0, f32::MAX / 16.0]),
        },
        Op::RecordBatch {
            technique: 2,
            f: 1.0,
            pdfs: pad32(&[1.0, 2.0, 3.0]),
        },
    ];
    let optimal = vec![
        sim32(Main, 14, 200, 2, 1.0),
        Op::Update(Main),
        sim32(Other, 15, 100, 4, 1.0),
        Op::Merge(MergeKind::MainFromOther),
        Op::Update(Main),
        Op::Update(Main),
    ];
    vec![
        seed(
            "ops_f32",
            "spec_costs_meq_n3",
            OpsInput {
                n: 3,
                main: spec,
                other: spec,
                ops: adaptive,
            },
        ),
        seed(
            "ops_f32",
            "invalid_samples_n2",
            OpsInput {
                n: 2,
                main: config32(Rule::InverseVariance, &[1.0, 1.0], 0.0, 2),
                other: config32(Rule::Equal, &[1.0, 1.0], 0.5, 2),
                ops: invalid_samples,
            },
        ),
        seed(
            "ops_f32",
            "invalid_configs_n3",
            OpsInput {
                n: 3,
                main: config32(Rule::SigmaEq, &[1.0, 0.0, 1.0], 0.0, 2),
                other: config32(
                    Rule::MEqEfficient,
                    &[1.0; 3],
                    f32::from_bits((1.0f32 / 3.0).to_bits() + 1),
                    0,
                ),
                ops: vec![
                    sim32(Main, 11, 200, 4, 1.0),
                    Op::Update(Main),
                    Op::Reset(Main),
                    Op::Reset(Other),
                ],
            },
        ),
        seed(
            "ops_f32",
            "subnormal_pdfs_n3",
            OpsInput {
                n: 3,
                main: config32(Rule::MEq, &[1.0; 3], 0.0, 2),
                other: config32(Rule::InverseSecondMoment, &[SUB32, 1.0, f32::MAX], 0.0, 2),
                ops: subnormal,
            },
        ),
        seed(
            "ops_f32",
            "self_merge_count_limit_n3",
            OpsInput {
                n: 3,
                main: config32(Rule::SigmaEq, &[1.0, 1.0, 1.0], BELOW_THIRD32 / 2.0, 2),
                other: config32(Rule::SigmaEq, &[1.0, 1.0, 1.0], 0.0, 2),
                ops: doubling,
            },
        ),
        seed(
            "ops_f32",
            "near_max_abs_n2",
            OpsInput {
                n: 2,
                main: config32(Rule::MEq, &[1.0, 2.0], 0.0, 2),
                other: config32(Rule::InverseVariance, &[f32::MAX, f32::MAX], 0.0, 2),
                ops: huge,
            },
        ),
        seed(
            "ops_f32",
            "counts_near_2_24_n8",
            OpsInput {
                n: 8,
                main: config32(
                    Rule::InverseSecondMoment,
                    &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0],
                    0.0125,
                    2,
                ),
                other: config32(Rule::Equal, &[1.0; 8], 0.0, 2),
                ops: counts,
            },
        ),
        seed(
            "ops_f32",
            "batch_huge_pdfs_n3",
            OpsInput {
                n: 3,
                main: config32(Rule::MEq, &[1.0, 1.0, 1.0], 0.1, 4),
                other: config32(Rule::MEq, &[1.0, 1.0, 1.0], 0.1, 4),
                ops: batch,
            },
        ),
        seed(
            "ops_f32",
            "optimal_n2",
            OpsInput {
                n: 2,
                main: config32(misalloc::Strategy::Optimal, &[1.0, 3.0], 0.05, 4),
                other: config32(misalloc::Strategy::Optimal, &[1.0, 3.0], 0.05, 4),
                ops: optimal,
            },
        ),
    ]
}

fn moments32(rows: &[[f32; 6]]) -> [TechniqueMoments<f32>; 8] {
    let mut out = [TechniqueMoments::default(); 8];
    for (m, r) in out.iter_mut().zip(rows) {
        *m = TechniqueMoments {
            mu_eq: r[0],
            sigma_eq: r[1],
            m_eq: r[2],
            mu: r[3],
            second_moment: r[4],
            variance: r[5],
        };
    }
    out
}

fn rules_seeds_f32() -> Vec<Seed> {
    let r = |n, floor, costs: &[f32], moments, f_scale, cost_scale, swap| RulesInput::<f32> {
        n,
        floor,
        costs: pad32(costs),
        moments,
        f_scale,
        cost_scale,
        swap,
    };
    let spec = spec_moments(1).map(|m| TechniqueMoments {
        mu_eq: m.mu_eq as f32,
        sigma_eq: m.sigma_eq as f32,
        m_eq: m.m_eq as f32,
        mu: m.mu as f32,
        second_moment: m.second_moment as f32,
        variance: m.variance as f32,
    });
    let spec3 = spec_moments(3).map(|m| TechniqueMoments {
        mu_eq: m.mu_eq as f32,
        sigma_eq: m.sigma_eq as f32,
        m_eq: m.m_eq as f32,
        mu: m.mu as f32,
        second_moment: m.second_moment as f32,
        variance: m.variance as f32,
    });
    let one = [1.0f32; 6];
    let two64 = 18_446_744_073_709_551_616.0f32;
    let mixed = moments32(&[
        [1.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        one,
        [1e-35, 1e-35, 1e-35, 1e-35, 1e-35, 1e-35],
        [1e30, 1e30, 1e30, 1e30, f32::MAX, f32::MAX],
        [-1.0, SUB32, SUB32, -1.0, SUB32, SUB32],
        [MAX_ABS32, MAX_ABS32, MAX_ABS32, MAX_ABS32, INF32, INF32],
        [two64, two64, two64, 2.0, two64, two64],
        [0.25, 0.125, 0.5, 0.25, 0.75, 0.5],
    ]);
    vec![
        seed(
            "rules_f32",
            "spec_example_1_costs",
            r(3, 0.0, &[1.0, 6.24, 3.28], spec, 150, 110, 8),
        ),
        seed(
            "rules_f32",
            "spec_example_3_infinite",
            r(3, 0.01, &[1.0; 3], spec3, 100, 130, 17),
        ),
        seed(
            "rules_f32",
            "all_zero_moments",
            r(2, 0.0, &[1.0, 1.0], moments32(&[[0.0; 6], [0.0; 6]]), 130, 126, 8),
        ),
        seed(
            "rules_f32",
            "nan_moment",
            r(2, 0.25, &[1.0, 2.0], moments32(&[one, [NAN32; 6]]), 128, 128, 8),
        ),
        seed(
            "rules_f32",
            "largest_valid_floor_n3",
            r(
                3,
                BELOW_THIRD32,
                &[1.0; 3],
                moments32(&[one, [2.0; 6], [0.5; 6]]),
                200,
                60,
                9,
            ),
        ),
        seed(
            "rules_f32",
            "floor_above_third_n3",
            r(
                3,
                f32::from_bits((1.0f32 / 3.0).to_bits() + 1),
                &[1.0; 3],
                moments32(&[one, one, one]),
                128,
                128,
                9,
            ),
        ),
        seed(
            "rules_f32",
            "subnormal_and_huge_costs",
            r(2, 0.0, &[SUB32, f32::MAX], moments32(&[one, one]), 128, 128, 8),
        ),
        seed(
            "rules_f32",
            "extremes_n8",
            r(
                8,
                0.0125,
                &[1.0, 2.0, SUB32, f32::MAX, 1e-35, 1e35, 0.5, 3.0],
                mixed,
                60,
                190,
                0x39,
            ),
        ),
        seed(
            "rules_f32",
            "scale_limits_n2",
            r(
                2,
                0.0,
                &[1.0, 4.0],
                moments32(&[[1.0, 2.0, 3.0, 1.0, 9.0, 5.0], [2.0, 0.5, 1.0, 2.0, 4.0, 0.25]]),
                0,
                255,
                8,
            ),
        ),
    ]
}

fn estimate_seeds_f32() -> Vec<Seed> {
    let est = |value, standard_error, samples| {
        Step::Add(Estimate::<f32> {
            value,
            standard_error,
            samples,
        })
    };
    let sample = |technique, f, pdfs: &[f32]| Step::Sample {
        technique,
        f,
        pdfs: pad32(pdfs),
    };
    let plan = |p: &[u32]| {
        let mut out = [0u32; 8];
        out[..p.len()].copy_from_slice(p);
        out
    };
    let doc_batch = vec![
        sample(0, 0.5, &[1.0, 1.0]),
        sample(1, 0.25, &[1.0, 0.5]),
        Step::Flush(plan(&[2, 2])),
        sample(0, 0.5, &[1.0, 1.0]),
        sample(0, 0.75, &[1.0, 1.5]),
        sample(1, 0.25, &[1.0, 0.5]),
        sample(1, 0.9, &[1.0, 1.8]),
        Step::Flush(plan(&[1, 1])),
        Step::AddOneSample,
        Step::Merge(false),
        Step::Merge(true),
    ];
    let bad_estimates = vec![
        est(1.0, 0.2, 100),
        est(4.0, 0.1, 300),
        est(NAN32, 1.0, 1),
        est(INF32, 1.0, 1),
        est(1.0, NAN32, 1),
        est(1.0, -1.0, 1),
        est(1.0, 1.0, 0),
        est(1.0, INF32, 1),
        est(-0.0, 0.0, 1),
        est(f32::MAX, 0.0, 2),
        est(1e30, 1e30, u64::MAX),
        est(1.0, 1.0, u64::MAX),
        est(1.0, 1.0, 1 << 40),
        est(MAX_ABS32, 1e10, 1 << 24),
        Step::Merge(true),
        Step::Merge(false),
    ];
    let samples_edge = vec![
        sample(0, 1.0, &[1.0, 0.0, 0.0]),
        sample(1, 1.0, &[0.0, 1.0, 0.0]),
        sample(2, MAX_ABS32, &[0.0, 0.0, 1.0]),
        sample(2, 1.0, &[0.0, 0.0, SUB32]),
        sample(0, -3.0, &[2.0, 1.0, 0.5]),
        sample(1, 0.0, &[2.0, 1.0, 0.5]),
        sample(0, 1e-30, &[SMALL_SUB32, SMALL_SUB32, 0.0]),
        sample(200, 1.0, &[1.0, 1.0, 1.0]),
        Step::Flush(plan(&[1, 1, 1])),
        Step::AddOneSample,
    ];
    vec![
        seed(
            "estimate_f32",
            "batch_doc_example_n2",
            EstimateInput {
                n: 2,
                weights: pad32(&[1.0, 1.0]),
                floor: 0.0,
                rule: Rule::MEq.into(),
                plan: plan(&[1, 1]),
                steps: doc_batch,
            },
        ),
        seed(
            "estimate_f32",
            "running_estimate_edges_n1",
            EstimateInput {
                n: 1,
                weights: pad32(&[1.0]),
                floor: 0.0,
                rule: Rule::Equal.into(),
                plan: plan(&[0]),
                steps: bad_estimates,
            },
        ),
        seed(
            "estimate_f32",
            "zero_weight_technique_n3",
            EstimateInput {
                n: 3,
                weights: pad32(&[1.0, 1.0, 0.0]),
                floor: 0.0,
                rule: Rule::InverseSecondMoment.into(),
                plan: plan(&[1, 1, 2]),
                steps: samples_edge,
            },
        ),
    ]
}

fn mixture_seeds_f32() -> Vec<Seed> {
    let m = |n, weights: &[f32], floor, costs: &[f32], budget, min, cost_budget, steps, draws: &[(f32, u64)]| {
        MixtureInput::<f32> {
            n,
            weights: pad32(weights),
            floor,
            costs: pad32(costs),
            budget,
            min,
            cost_budget,
            steps,
            draws: draws.to_vec(),
        }
    };
    let us = [
        (0.0, 0),
        (0.5, 1 << 63),
        (1.0, u64::MAX),
        (NAN32, 0xff_ffff_ffff),
        (-1.0, 1 << 40),
        (1.0 - f32::EPSILON / 2.0, (1 << 40) - 1),
    ];
    vec![
        seed(
            "mixture_f32",
            "doc_example_n3",
            m(3, &[0.5, 0.3, 0.2], 0.0, &[1.0, 2.0, 3.0], 7, 2, 100.0, 64, &us),
        ),
        seed(
            "mixture_f32",
            "zero_weight_n3",
            m(3, &[0.5, 0.0, 0.5], 0.0, &[1.0, 1.0, 1.0], 10, 0, 10.0, 1020, &us),
        ),
        seed(
            "mixture_f32",
            "subnormal_weights_n2",
            m(2, &[SUB32, 1.0], 0.5, &[SUB32, SUB32], 255, 1, 0.0, 256, &us),
        ),
        seed(
            "mixture_f32",
            "huge_weights_n8",
            m(
                8,
                &[f32::MAX; 8],
                0.125,
                &[f32::MAX; 8],
                (1 << 24) - 1,
                100,
                f32::MAX,
                512,
                &us,
            ),
        ),
        seed(
            "mixture_f32",
            "invalid_weights_n2",
            m(2, &[NAN32, 1.0], -0.0, &[1.0, 0.0], 5, 5, -0.0, 8, &us),
        ),
        seed(
            "mixture_f32",
            "largest_valid_floor_n3",
            m(
                3,
                &[1.0, 1.0, 1.0],
                BELOW_THIRD32,
                &[1.0, 6.24, 3.28],
                100,
                34,
                1e9,
                1020,
                &us,
            ),
        ),
        seed(
            "mixture_f32",
            "cost_budget_remainders_n2",
            m(2, &[1.0, 1.0], 0.0, &[1.0, 100.0], 3, 0, 150.0, 16, &us),
        ),
        seed(
            "mixture_f32",
            "counts_near_2_24_n2",
            m(2, &[1.0, 3.0], 0.0, &[1.0, 2.0], (1 << 24) - 1, 1 << 22, 3.3e7, 16, &us),
        ),
    ]
}

fn moments_seeds_f32() -> Vec<Seed> {
    let s = |values: Vec<(f32, f32, u8)>| MomentsInput::<f32> { values };
    vec![
        seed(
            "moments_f32",
            "doc_example",
            s(vec![(1.0, 1.0, 0), (2.0, 2.0, 1), (4.0, 4.0, 2)]),
        ),
        seed(
            "moments_f32",
            "extremes",
            s(vec![
                (MAX_ABS32, 1.0, 0),
                (-MAX_ABS32, 1.0, 1),
                (MAX_ABS32, -MAX_ABS32, 2),
                (NAN32, 0.0, 3),
                (INF32, 1.0, 0),
                (SUB32, -SUB32, 1),
                (f32::MAX, 0.0, 2),
                (-0.0, 0.0, 3),
                (f32::from_bits(MAX_ABS32.to_bits() + 1), 0.0, 0),
            ]),
        ),
        seed(
            "moments_f32",
            "large_mean_small_spread",
            s((0..64)
                .map(|k| (1e6 + k as f32 * 0.125, 1e-38 * k as f32, (k % 4) as u8))
                .collect()),
        ),
        seed(
            "moments_f32",
            "alternating_signs",
            s((0..128)
                .map(|k| (if k % 2 == 0 { 1e18 } else { -1e18 }, k as f32, (k / 32) as u8))
                .collect()),
        ),
    ]
}

/// Every seed of every target.
pub fn all() -> Vec<Seed> {
    let mut seeds = ops_seeds();
    seeds.extend(rules_seeds());
    seeds.extend(estimate_seeds());
    seeds.extend(mixture_seeds());
    seeds.extend(moments_seeds());
    seeds.extend(ops_seeds_f32());
    seeds.extend(rules_seeds_f32());
    seeds.extend(estimate_seeds_f32());
    seeds.extend(mixture_seeds_f32());
    seeds.extend(moments_seeds_f32());
    seeds.extend(control_variates_seeds::<f64>("control_variates"));
    seeds.extend(control_variates_seeds::<f32>("control_variates_f32"));
    seeds.extend(c_api_seeds());
    seeds.extend(forgetting_seeds::<f64>("forgetting"));
    seeds.extend(forgetting_seeds::<f32>("forgetting_f32"));
    seeds.extend(checkpoint_seeds::<f64>("checkpoint"));
    seeds.extend(checkpoint_seeds::<f32>("checkpoint_f32"));
    seeds
}

/// Runs one input of a target by name (decoding it as libFuzzer would).
pub fn run(target: &str, bytes: &[u8]) {
    use arbitrary::{Arbitrary, Unstructured};
    fn decode<'a, T: Arbitrary<'a>>(bytes: &'a [u8]) -> T {
        T::arbitrary_take_rest(Unstructured::new(bytes)).expect("every byte string decodes")
    }
    match target {
        "ops" => crate::ops::run::<f64>(&decode(bytes)),
        "rules" => crate::rules::run::<f64>(&decode(bytes)),
        "estimate" => crate::estimate::run::<f64>(&decode(bytes)),
        "mixture" => crate::mixture::run::<f64>(&decode(bytes)),
        "moments" => crate::moments::run::<f64>(&decode(bytes)),
        "ops_f32" => crate::ops::run::<f32>(&decode(bytes)),
        "rules_f32" => crate::rules::run::<f32>(&decode(bytes)),
        "estimate_f32" => crate::estimate::run::<f32>(&decode(bytes)),
        "mixture_f32" => crate::mixture::run::<f32>(&decode(bytes)),
        "moments_f32" => crate::moments::run::<f32>(&decode(bytes)),
        "control_variates" => crate::control_variates::run::<f64>(&decode(bytes)),
        "control_variates_f32" => crate::control_variates::run::<f32>(&decode(bytes)),
        "c_api" => crate::c_api::run(&decode(bytes)),
        "forgetting" => crate::forgetting::run::<f64>(&decode(bytes)),
        "forgetting_f32" => crate::forgetting::run::<f32>(&decode(bytes)),
        "checkpoint" => crate::checkpoint::run::<f64>(&decode(bytes)),
        "checkpoint_f32" => crate::checkpoint::run::<f32>(&decode(bytes)),
        other => panic!("unknown target {other}"),
    }
}

/// Every target, the `f64` ones first (`run.sh` runs them in `cargo fuzz list`'s order).
pub const TARGETS: [&str; 17] = [
    "ops",
    "rules",
    "estimate",
    "mixture",
    "moments",
    "ops_f32",
    "rules_f32",
    "estimate_f32",
    "mixture_f32",
    "moments_f32",
    "control_variates",
    "control_variates_f32",
    "c_api",
    "forgetting",
    "forgetting_f32",
    "checkpoint",
    "checkpoint_f32",
];

/// The seeds of `checkpoint` and `checkpoint_f32`: a valid checkpoint of
/// every state type the selector names, with N = 3 and with another N,
/// after 300 samples under one of the strategies.
fn checkpoint_seeds<F: FuzzFloat>(target: &'static str) -> Vec<Seed>
where
    CheckpointInput<F>: Input,
{
    const NAMES: [&str; 9] = [
        "plain_cumulative",
        "control_variates_cumulative",
        "precision_weighted_cumulative",
        "plain_forgetting",
        "control_variates_forgetting",
        "precision_weighted_forgetting",
        "sequence",
        "controlled_batch",
        "running_estimate",
    ];
    let mut out = Vec::new();
    for (kind, name) in (0u8..).zip(NAMES) {
        let strategy = misalloc::Strategy::ALL[usize::from(kind) % 8];
        for count in [2, [0, 1, 3][usize::from(kind) % 3]] {
            let n = crate::checkpoint::COUNTS[usize::from(count)];
            let file: &'static str = Box::leak(format!("{name}_n{n}").into_boxed_str());
            out.push(seed(
                target,
                file,
                crate::checkpoint::valid::<F>(count, kind, strategy, 300),
            ));
        }
    }
    out
}

/// The seeds of `control_variates` and `control_variates_f32`, the same
/// inputs in each type (constants rounded to it once; `MAX_ABS`, the
/// subnormals and `MAX` are the type's own).
fn control_variates_seeds<F: FuzzFloat>(target: &'static str) -> Vec<Seed>
where
    ControlVariatesInput<F>: Input,
{
    use crate::control_variates::Op as CvOp;
    use Who::{Main, Other};
    let l = lit::<F>;
    let config = |rule: misalloc::Strategy, floor: f64, warmup: u64| ConfigIn::<F> {
        rule,
        costs: {
            let mut c = [F::ZERO; 8];
            c[..3].copy_from_slice(&[l(1.0), l(6.24), l(3.28)]);
            c
        },
        floor: l(floor),
        warmup,
    };
    let rec = |who: Who, technique: usize, f: F, p: [F; 3]| CvOp::Record {
        who,
        technique,
        f,
        pdfs: p,
    };
    let sim = |who: Who, seed: u64, count: u8, integrand: u8, scale: f64| CvOp::Simulate {
        who,
        seed,
        count,
        integrand,
        scale: l(scale),
    };
    let p = |a: f64, b: f64, c: f64| [l(a), l(b), l(c)];
    let (one, nan, inf, sub) = (F::ONE, F::NAN, F::INFINITY, F::MIN_SUBNORMAL);
    let s = |name: &'static str, config: ConfigIn<F>, ops: Vec<CvOp<F>>| {
        seed(target, name, ControlVariatesInput { config, ops })
    };
    let equal = misalloc::Strategy::Rule(Rule::Equal);
    let co = |count: u64, y: [F; 2], z: [F; 3], zz: [[F; 3]; 3], zy: [F; 3]| {
        CvOp::Fit(CoMoments {
            count,
            y_mean: y[0],
            y_sum_sq_dev: y[1],
            z_mean: z,
            z_sum_sq_dev: zz,
            zy_sum_dev: zy,
        })
    };
    let diag = |a: F, b: F, c: F| [[a, F::ZERO, F::ZERO], [F::ZERO, b, F::ZERO], [F::ZERO, F::ZERO, c]];
    vec![
        // Equal α, an integrand in the span of the pdfs, then 1/√x and a step.
        s(
            "simulate_equal",
            config(equal, 0.01, 2),
            vec![
                sim(Main, 1, 200, 2, 1.0),
                CvOp::Estimate,
                sim(Main, 2, 200, 3, 1.0),
                CvOp::Update(Main),
                sim(Main, 3, 100, 6, 2.0),
                CvOp::Estimate,
            ],
        ),
        // The optimal mixture stepping on the control-variate residual, with a fork.
        s(
            "optimal_residual",
            config(misalloc::Strategy::Optimal, 0.01, 2),
            vec![
                sim(Main, 4, 255, 2, 1.0),
                sim(Main, 5, 255, 4, 1.0),
                CvOp::Update(Main),
                CvOp::Fork,
                sim(Other, 6, 200, 4, 1.0),
                CvOp::Merge(MergeKind::MainFromOther),
                CvOp::Update(Main),
                sim(Main, 7, 255, 3, -1.0),
                CvOp::Update(Main),
                CvOp::Estimate,
            ],
        ),
        // Every documented refusal of a sample, on each path.
        s(
            "invalid_samples",
            config(misalloc::Strategy::Rule(Rule::MEq), 0.0, 2),
            vec![
                rec(Main, 0, nan, p(1.0, 1.0, 1.0)),
                rec(Main, 0, inf, p(1.0, 1.0, 1.0)),
                rec(Main, 0, one, [inf, one, one]),
                rec(Main, 0, one, [one, nan, one]),
                rec(Main, 0, one, p(1.0, -1.0, 1.0)),
                rec(Main, 0, one, p(-0.0, 0.0, 0.0)),
                rec(Main, 1, one, p(1.0, 0.0, 1.0)),
                rec(Main, 0, one, [sub, F::ZERO, F::ZERO]),
                rec(Main, 0, F::MAX_ABS, p(0.5, 0.5, 0.5)),
                rec(Main, 0, one, [F::MAX, F::MAX, F::MAX]),
                rec(Main, 130, one, p(1.0, 1.0, 1.0)),
                rec(Main, usize::MAX, one, p(1.0, 1.0, 1.0)),
                CvOp::Learn {
                    who: Main,
                    technique: 1,
                    f: l(-0.0),
                    pdfs: p(0.0, 1.0, 0.0),
                },
                CvOp::RecordBatch {
                    technique: 0,
                    f: one,
                    pdfs: [one, nan, one],
                },
                CvOp::BatchRecord {
                    technique: 0,
                    f: one,
                    pdfs: p(-1.0, 1.0, 1.0),
                },
            ],
        ),
        // A complete controlled batch, one sample beyond its plan, a new plan.
        s(
            "controlled_batch",
            config(equal, 0.0, 2),
            vec![
                CvOp::PlanBatch { budget: 6, min: 1 },
                CvOp::RecordBatch {
                    technique: 0,
                    f: l(1.5),
                    pdfs: p(1.0, 0.5, 0.25),
                },
                CvOp::RecordBatch {
                    technique: 0,
                    f: l(0.75),
                    pdfs: p(1.0, 1.5, 2.25),
                },
                CvOp::RecordBatch {
                    technique: 1,
                    f: l(2.0),
                    pdfs: p(1.0, 1.25, 1.0),
                },
                CvOp::BatchRecord {
                    technique: 1,
                    f: l(-1.0),
                    pdfs: p(1.0, 1.75, 2.5),
                },
                CvOp::BatchRecord {
                    technique: 2,
                    f: l(0.25),
                    pdfs: p(1.0, 1.875, 2.75),
                },
                CvOp::BatchRecord {
                    technique: 2,
                    f: l(3.0),
                    pdfs: p(1.0, 1.0, 0.75),
                },
                CvOp::Estimate,
                CvOp::BatchRecord {
                    technique: 2,
                    f: one,
                    pdfs: p(1.0, 1.0, 1.0),
                },
                CvOp::PlanBatch { budget: 0, min: 0 },
                CvOp::Estimate,
            ],
        ),
        // Forks merged both ways and the state into itself until counts grow.
        s(
            "merges",
            config(misalloc::Strategy::Rule(Rule::SigmaEq), 0.05, 4),
            vec![
                sim(Main, 8, 60, 5, 1.0),
                CvOp::Fork,
                sim(Other, 9, 60, 5, 1.0),
                CvOp::Merge(MergeKind::MainFromOther),
                CvOp::Merge(MergeKind::OtherFromMain),
                CvOp::Merge(MergeKind::MainFromItself),
                CvOp::Merge(MergeKind::MainFromItself),
                CvOp::Merge(MergeKind::MainFromItself),
                CvOp::Update(Main),
                CvOp::Estimate,
            ],
        ),
        // Identical pdfs: every Z_k is zero but for rounding.
        s(
            "identical_pdfs",
            config(equal, 0.0, 2),
            (0..48)
                .map(|k| {
                    let x = l((f64::from(k) + 0.5) / 48.0);
                    rec(Main, k as usize % 3, one + x, [x + x, x + x, x + x])
                })
                .chain([CvOp::Estimate])
                .collect(),
        ),
        // `1/v` with a zero-variance technique and no floor: α becomes
        // (1, 0, 0); then samples of the techniques never drawn.
        s(
            "never_drawn",
            config(misalloc::Strategy::Rule(Rule::InverseVariance), 0.0, 2),
            vec![
                rec(Main, 0, one, p(1.0, 0.5, 0.25)),
                rec(Main, 0, one, p(1.0, 1.5, 2.0)),
                rec(Main, 1, one, p(1.0, 1.0, 0.75)),
                rec(Main, 1, l(2.0), p(1.0, 1.5, 1.5)),
                rec(Main, 2, one, p(1.0, 1.0, 1.0)),
                rec(Main, 2, l(3.0), p(1.0, 1.75, 2.5)),
                CvOp::Update(Main),
                rec(Main, 1, one, p(0.0, 1.0, 1.0)),
                rec(Main, 0, one, p(1.0, 1.0, 1.0)),
                CvOp::Learn {
                    who: Main,
                    technique: 2,
                    f: one,
                    pdfs: p(0.0, 0.0, 1.0),
                },
                sim(Main, 10, 40, 1, 1.0),
                CvOp::Estimate,
            ],
        ),
        // Ratios at the magnitude limit, subnormal pdfs, huge pdfs.
        s(
            "extreme_ratios",
            config(misalloc::Strategy::Rule(Rule::InverseSecondMoment), 0.01, 2),
            vec![
                rec(Main, 0, F::MAX_ABS, p(1.0, 1.0, 1.0)),
                rec(Main, 1, -F::MAX_ABS, p(1.0, 1.0, 1.0)),
                rec(Main, 2, F::ZERO, [sub, sub, sub]),
                rec(Main, 0, sub, [sub, sub, sub]),
                rec(Main, 1, one, [F::MAX / l(16.0), F::MAX / l(16.0), F::MAX / l(16.0)]),
                rec(Main, 2, one, [F::MIN_POSITIVE, one, F::MIN_POSITIVE]),
                rec(Main, 0, one, [one, F::MAX / l(16.0), sub]),
                CvOp::Estimate,
                CvOp::Merge(MergeKind::MainFromItself),
            ],
        ),
        // Frozen and thawed.
        s(
            "frozen",
            config(misalloc::Strategy::Rule(Rule::MEq), 0.02, 2),
            vec![
                sim(Main, 11, 40, 4, 1.0),
                CvOp::Toggle(Main),
                CvOp::Update(Main),
                sim(Main, 12, 40, 4, 1.0),
                CvOp::Toggle(Main),
                CvOp::Update(Main),
                CvOp::Toggle(Other),
                CvOp::Fork,
                CvOp::Update(Other),
            ],
        ),
        // fit_control_variates on co-moments no state would hold.
        s(
            "fit_edges",
            config(equal, 0.0, 2),
            vec![
                co(0, [one, one], [F::ZERO; 3], diag(one, one, one), [F::ZERO; 3]),
                co(1, [one, one], [F::ZERO; 3], diag(one, one, one), [one; 3]),
                co(2, [one, one], [F::ZERO; 3], diag(one, one, one), [one; 3]),
                co(
                    3,
                    [one, l(8.0)],
                    p(0.1, -0.2, 0.3),
                    diag(l(2.0), l(3.0), l(4.0)),
                    p(1.0, -1.5, 2.0),
                ),
                co(
                    10,
                    [one, l(8.0)],
                    p(0.1, -0.1, 0.0),
                    [[l(2.0), l(-2.0), F::ZERO], [nan, l(2.0), F::ZERO], [inf, inf, F::ZERO]],
                    p(4.0, -4.0, 0.0),
                ),
                co(10, [one, l(-1.0)], [F::ZERO; 3], diag(one, one, one), [F::ZERO; 3]),
                co(10, [one, one], [F::ZERO; 3], diag(l(-1.0), one, one), [F::ZERO; 3]),
                co(10, [nan, one], [F::ZERO; 3], diag(one, one, one), [F::ZERO; 3]),
                co(
                    u64::MAX,
                    [F::MAX, F::MAX],
                    [F::MAX, -F::MAX, sub],
                    diag(F::MAX, sub, F::ZERO),
                    [F::MAX, sub, -F::MAX],
                ),
                co(1 << 53, [l(1e-3), sub], [sub; 3], diag(sub, sub, sub), [sub; 3]),
                co(
                    u64::from(u32::MAX),
                    [one, one],
                    [F::MAX_ABS; 3],
                    [[one, F::MAX, F::MAX], [F::ZERO, one, F::MAX], [F::ZERO, F::ZERO, one]],
                    [F::MAX; 3],
                ),
            ],
        ),
    ]
}

/// The seeds of `c_api`: per state type, an `init`, a sampling loop of
/// plausible records with updates, estimates, budgets, a fork, records into
/// it and a merge; then each bad-input operation once. Raw bytes in the
/// format of `misalloc_fuzz::c_api` (op byte, then its arguments).
fn c_api_seeds() -> Vec<Seed> {
    let mut seeds = Vec::new();
    for (pick, name) in [
        (1u8, "loop_state3_f64"),
        (7, "loop_cv_state8_f64"),
        (9, "loop_state3_f32"),
        (13, "loop_cv_state3_f32"),
    ] {
        let n = [2u8, 3, 4, 8][usize::from(pick % 4)];
        let mut b = vec![pick];
        // init: MEq (3), warm-up 2, floor 0.01 (tag 1, 41/4096), unit costs
        b.extend([0, 3, 2, 1, 41, 0]);
        b.extend(std::iter::repeat_n(1u8, usize::from(n)));
        b.push(1); // no raw warm-up
        for k in 0u8..48 {
            // record: technique k % n, f = (k + 1)/16, pdfs 1 + j/8
            b.extend([1, 1 + k % n, 1]);
            b.extend(u16::from(k + 1).wrapping_mul(256).to_le_bytes());
            for j in 0..n {
                b.push(1);
                b.extend((4096u16 + u16::from(j) * 512).to_le_bytes());
            }
            if k % 8 == 7 {
                b.push(5); // update
            }
        }
        b.extend([8, 1, 6, 1, 0, 8]); // estimate, select
        b.extend(0x0123_4567_89AB_CDEFu64.to_le_bytes());
        b.extend([7]); // budgets
        b.extend(1000u32.to_le_bytes());
        b.extend(2u32.to_le_bytes());
        b.extend([1, 0, 40]);
        b.extend([10, 0]); // fork
        b.extend([4, 1, 1, 0, 16]); // record into the worker
        for _ in 0..n {
            b.extend([1, 0, 16]);
        }
        b.extend([9, 1, 9, 0, 8, 0]); // merge the worker, main into itself, take
        seeds.push(seed("c_api", name, CApiInput(b)));
    }
    // Bad input on a state2_f64: NaNs (raw bits), techniques out of range,
    // null pointers, misaligned and garbage blocks, another type, released.
    let mut b = vec![0u8, 0, 3, 8, 1, 0, 1, 1, 1];
    b.extend([1, 0]); // record: raw technique...
    b.extend(u32::MAX.to_le_bytes());
    b.push(0);
    b.extend(f64::NAN.to_bits().to_le_bytes());
    b.extend([0]);
    b.extend(f64::INFINITY.to_bits().to_le_bytes());
    b.extend([0]);
    b.extend((-1.0f64).to_bits().to_le_bytes());
    b.extend([11, 12, 3, 13]);
    b.extend((0..200u8).map(|k| k.wrapping_mul(37)));
    b.extend([14, 10, 1, 2, 1, 1]);
    b.extend([0, 42, 1, 1, 0, 0]); // init with an unknown strategy
    seeds.push(seed("c_api", "bad_input", CApiInput(b)));
    seeds
}

/// The seeds of `forgetting` and `forgetting_f32`, the same inputs in each
/// type (constants rounded to it once; `MAX_ABS`, the subnormals and `MAX`
/// are the type's own).
fn forgetting_seeds<F: FuzzFloat>(target: &'static str) -> Vec<Seed>
where
    ForgettingInput<F>: Input,
{
    use crate::forgetting::{Loop, Op as FOp, Sample};
    use misalloc::Strategy;
    use Who::{Main, Other};
    let l = lit::<F>;
    let config = |n: usize, rule: Strategy, floor: f64, warmup: u64| ConfigIn::<F> {
        rule,
        costs: core::array::from_fn(|k| {
            if k < n {
                l([1.0, 6.24, 3.28, 0.5][k % 4])
            } else {
                F::ZERO
            }
        }),
        floor: l(floor),
        warmup,
    };
    let sample = |technique: usize, f: F, p: &[F]| Sample {
        technique,
        f,
        pdfs: core::array::from_fn(|k| p.get(k).copied().unwrap_or(F::ZERO)),
    };
    let rec = |who: Who, technique: usize, f: F, p: &[F]| FOp::Record(who, sample(technique, f, p));
    let learn = |who: Who, technique: usize, f: F, p: &[F]| FOp::Learn(who, sample(technique, f, p));
    let sim = |who: Who, seed: u64, count: u8, integrand: u8, scale: f64| {
        FOp::Simulate(
            who,
            Loop {
                seed,
                count,
                integrand,
                scale: l(scale),
            },
        )
    };
    let s = |name: &'static str, n: usize, config: ConfigIn<F>, half_life: u64, ops: Vec<FOp<F>>| {
        seed(
            target,
            name,
            ForgettingInput {
                n,
                config,
                half_life,
                ops,
            },
        )
    };
    let (one, nan, inf, sub) = (F::ONE, F::NAN, F::INFINITY, F::MIN_SUBNORMAL);
    let meq = Strategy::Rule(Rule::MEq);
    vec![
        // Every operation once, forgetting with a half-life of 16 samples.
        s(
            "every_op_n3",
            3,
            config(3, meq, 0.01, 2),
            16,
            vec![
                sim(Main, 1, 64, 2, 1.0),
                rec(Main, 0, l(0.5), &[l(1.0), l(0.5), l(0.25)]),
                learn(Main, 1, l(2.0), &[l(1.0), l(1.5), l(2.0)]),
                FOp::Update(Main),
                FOp::TakeEstimate(Main),
                FOp::Fork,
                sim(Other, 2, 40, 4, 1.0),
                FOp::Merge(MergeKind::MainFromOther),
                FOp::Update(Main),
                FOp::Toggle(Main),
                FOp::Update(Main),
                FOp::Toggle(Main),
                FOp::TakeEstimate(Main),
                FOp::TakeEstimate(Other),
            ],
        ),
        // The shortest half-life: each sample halves every older weight.
        s(
            "half_life_one_n1",
            1,
            config(1, Strategy::Rule(Rule::InverseVariance), 0.0, 2),
            1,
            vec![
                sim(Main, 3, 200, 5, 1.0),
                FOp::Update(Main),
                FOp::TakeEstimate(Main),
                sim(Main, 4, 100, 3, 1.0),
                FOp::Update(Main),
            ],
        ),
        // The optimal mixture's schedule on the weight remembered, N = 8.
        s(
            "optimal_n8",
            8,
            config(8, Strategy::Optimal, 0.01, 2),
            64,
            vec![
                sim(Main, 5, 255, 4, 1.0),
                sim(Main, 6, 255, 3, 1.0),
                FOp::Update(Main),
                FOp::TakeEstimate(Main),
                sim(Main, 7, 255, 2, -1.0),
            ],
        ),
        // A half-life of u64::MAX, under Kleiss–Pittau: nothing is forgotten.
        s(
            "never_forgets_n2",
            2,
            config(2, Strategy::KleissPittau, 0.05, 4),
            u64::MAX,
            vec![sim(Main, 8, 200, 6, 1.0), FOp::Update(Main), sim(Main, 9, 100, 1, 2.0)],
        ),
        // Every documented refusal of a sample, and ratios at the limit.
        s(
            "invalid_samples_n2",
            2,
            config(2, Strategy::Rule(Rule::SigmaEq), 0.0, 2),
            3,
            vec![
                rec(Main, 0, nan, &[one, one]),
                rec(Main, 0, inf, &[one, one]),
                rec(Main, 0, one, &[inf, one]),
                rec(Main, 0, one, &[one, nan]),
                rec(Main, 0, one, &[one, l(-1.0)]),
                rec(Main, 0, one, &[l(-0.0), F::ZERO]),
                rec(Main, 1, one, &[one, F::ZERO]),
                rec(Main, 0, one, &[sub, F::ZERO]),
                rec(Main, 0, F::MAX_ABS, &[l(0.5), l(0.5)]),
                rec(Main, 0, one, &[F::MAX, F::MAX]),
                rec(Main, 130, one, &[one, one]),
                rec(Main, usize::MAX, one, &[one, one]),
                rec(Main, 0, F::MAX_ABS, &[one, one]),
                rec(Main, 1, -F::MAX_ABS, &[one, one]),
                rec(Main, 0, F::MAX_ABS, &[one, one]),
                learn(Main, 1, -F::MAX_ABS, &[one, one]),
                learn(Main, 1, l(-0.0), &[F::ZERO, one]),
                rec(Main, 0, sub, &[sub, sub]),
                FOp::Update(Main),
            ],
        ),
        // A zero half-life is refused; the samples then forget at once.
        s(
            "invalid_half_life_n3",
            3,
            config(3, Strategy::Rule(Rule::InverseSecondMoment), 0.02, 3),
            0,
            vec![sim(Main, 10, 120, 7, 1.0), FOp::Update(Main), sim(Main, 11, 60, 0, 1.0)],
        ),
        // Frames: the estimate taken between loops whose integrand changes.
        s(
            "frames_n3",
            3,
            config(3, Strategy::Rule(Rule::Equal), 0.0, 2),
            4096,
            vec![
                sim(Main, 12, 100, 2, 1.0),
                FOp::TakeEstimate(Main),
                sim(Main, 13, 100, 3, 1.0),
                FOp::TakeEstimate(Main),
                FOp::TakeEstimate(Main),
                sim(Main, 14, 100, 6, 3.0),
                FOp::Update(Main),
            ],
        ),
        // A technique the rule leaves at α = 0 (no floor) is never drawn
        // again: its weights decay until its squared weights, then its
        // weights underflow, and the update then waits for it (WarmingUp).
        s(
            "forgotten_technique_n2",
            2,
            config(2, Strategy::Rule(Rule::InverseVariance), 0.0, 2),
            1,
            (0..4)
                .flat_map(|k| {
                    [
                        learn(Main, 0, one, &[one, one]),
                        learn(Main, 1, l(f64::from(k)), &[one, one]),
                    ]
                })
                .chain([FOp::Update(Main)])
                .chain((0..5).map(|k| sim(Main, 20 + k, 255, 1, 1.0)))
                .chain([FOp::Update(Main)])
                .collect(),
        ),
        // Forks merged both ways and the state into itself.
        s(
            "merges_n2",
            2,
            config(2, Strategy::Rule(Rule::MEqEfficient), 0.05, 2),
            32,
            vec![
                sim(Main, 15, 60, 5, 1.0),
                FOp::Fork,
                sim(Other, 16, 60, 5, 1.0),
                FOp::Merge(MergeKind::MainFromOther),
                FOp::Merge(MergeKind::OtherFromMain),
                FOp::Merge(MergeKind::MainFromItself),
                FOp::Update(Main),
                FOp::Fork,
                FOp::Merge(MergeKind::MainFromOther),
            ],
        ),
    ]
}

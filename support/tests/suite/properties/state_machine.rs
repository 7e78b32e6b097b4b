//! Operation sequences on a `SampleAllocator`: the invariants after every
//! operation, error atomicity, determinism.

use std::fmt::Debug;

use misalloc::{spent, Batch, Config, Error, Mixture, Rule, SampleAllocator, Update};
use misalloc_support::oracle::{self, assert_same_state, bits, estimate_bits, same_bits};
use proptest::collection::vec;
use proptest::prelude::*;

use super::config_persisting_to;
use super::float::TestFloat;
use super::stream::{raw_of, stream_of, Corrupt, Raw, Stream};
use super::values::config_of;

/// The suite's property configuration, with this module's regression file.
fn proptest_config() -> ProptestConfig {
    config_persisting_to(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/proptest-regressions/suite/properties/state_machine.txt"
    ))
}

#[derive(Clone, Debug)]
pub(super) enum Op<F = f64> {
    Record(Raw<F>),
    Learn(Raw<F>),
    Update,
    Freeze,
    Unfreeze,
    /// Merge the state of another worker that recorded these samples.
    Merge(Vec<Raw<F>>),
    PlanBatch(u32, u32),
    RecordBatch(Raw<F>),
    Select(F),
    Budget(u32, u32),
    CostBudget(F),
}

pub(super) fn sample_budget_value() -> impl Strategy<Value = u32> {
    prop_oneof![Just(0), Just(1), Just(u32::MAX), 0u32..100, any::<u32>()]
}

fn cost_budget_value<F: TestFloat>() -> impl Strategy<Value = F> {
    prop_oneof![
        4 => (0.0..1e4f64).prop_map(F::from_f64),
        1 => prop_oneof![
            Just(F::ZERO), Just(-F::ZERO), Just(F::nan()), Just(F::INFINITY), Just(-F::ONE), Just(F::huge())
        ],
        1 => F::wild(),
    ]
}

fn op<F: TestFloat>(n: usize) -> impl Strategy<Value = Op<F>> {
    prop_oneof![
        10 => raw_of::<F>(n, 0.3).prop_map(Op::Record),
        3 => raw_of::<F>(n, 0.3).prop_map(Op::Learn),
        3 => Just(Op::Update),
        1 => Just(Op::Freeze),
        1 => Just(Op::Unfreeze),
        1 => vec(raw_of::<F>(n, 0.2), 0..24).prop_map(Op::Merge),
        1 => (0u32..64, 0u32..8).prop_map(|(b, m)| Op::PlanBatch(b, m)),
        3 => raw_of::<F>(n, 0.3).prop_map(Op::RecordBatch),
        1 => F::any_u().prop_map(Op::Select),
        1 => (sample_budget_value(), prop_oneof![0u32..8, any::<u32>()]).prop_map(|(b, m)| Op::Budget(b, m)),
        1 => cost_budget_value::<F>().prop_map(Op::CostBudget),
    ]
}

pub(super) fn ops<F: TestFloat>(n: usize) -> impl Strategy<Value = Vec<Op<F>>> {
    vec(op::<F>(n), 0..160)
}

pub(super) struct World<const N: usize, F: TestFloat = f64> {
    pub(super) mis: SampleAllocator<N, F>,
    pub(super) batch: Batch<N, F>,
    stream: Stream,
}

impl<const N: usize, F: TestFloat> World<N, F> {
    fn new(config: Config<N, F>, stream: Stream) -> Self {
        World {
            mis: SampleAllocator::new(config).expect("valid config"),
            batch: Batch::new([0; N]),
            stream,
        }
    }

    /// Applies one operation, checking what it promises; then the invariants.
    fn apply(&mut self, op: &Op<F>) -> Result<(), TestCaseError> {
        let before = self.mis.clone();
        let batch_before = self.batch.clone();
        match op {
            Op::Record(raw) => {
                let (t, f, p) = self.stream.realise_as::<N, F>(raw);
                match self.mis.record(t, f, &p) {
                    Ok(c) => {
                        prop_assert!(c.is_finite());
                        self.check_learned(&before, t)?;
                        let n = before.estimate().map_or(0, |e| e.samples);
                        prop_assert_eq!(self.mis.estimate().map(|e| e.samples), Some(n + 1));
                    }
                    Err(_) => assert_same_state(&before, &self.mis, "record error"),
                }
            }
            Op::Learn(raw) => {
                let (t, f, p) = self.stream.realise_as::<N, F>(raw);
                match self.mis.learn(t, f, &p) {
                    Ok(()) => {
                        self.check_learned(&before, t)?;
                        prop_assert_eq!(estimate_bits(before.estimate()), estimate_bits(self.mis.estimate()));
                    }
                    Err(e) => {
                        prop_assert_ne!(e, Error::ZeroMixtureDensity);
                        assert_same_state(&before, &self.mis, "learn error");
                    }
                }
            }
            Op::Update => {
                let outcome = self.mis.update();
                if outcome != Update::Updated {
                    assert_same_state(&before, &self.mis, "update without change");
                }
                let warm = before
                    .samples()
                    .iter()
                    .all(|&n| n >= u64::from(before.config().warmup().samples()));
                let expected_skip = if before.is_frozen() {
                    Some(Update::Frozen)
                } else if !warm {
                    Some(Update::WarmingUp)
                } else {
                    None
                };
                match expected_skip {
                    Some(skip) => prop_assert_eq!(outcome, skip),
                    None => prop_assert!(matches!(outcome, Update::Updated | Update::NoInformation)),
                }
            }
            Op::Freeze => {
                self.mis.freeze();
                prop_assert!(self.mis.is_frozen());
            }
            Op::Unfreeze => {
                self.mis.unfreeze();
                prop_assert!(!self.mis.is_frozen());
            }
            Op::Merge(raws) => {
                let mut other = SampleAllocator::new(*self.mis.config()).expect("valid config");
                for raw in raws {
                    let (t, f, p) = self.stream.realise_as::<N, F>(raw);
                    let _ = other.record(t, f, &p);
                }
                match self.mis.merge(&other) {
                    Ok(()) => {
                        for i in 0..N {
                            prop_assert_eq!(self.mis.samples()[i], before.samples()[i] + other.samples()[i]);
                        }
                        prop_assert_eq!(bits(self.mis.alpha()), bits(before.alpha()));
                        prop_assert_eq!(self.mis.is_frozen(), before.is_frozen());
                    }
                    Err(e) => {
                        prop_assert_eq!(e, Error::Overflow);
                        assert_same_state(&before, &self.mis, "merge error");
                    }
                }
            }
            Op::PlanBatch(budget, minimum) => {
                self.batch = self.mis.plan_batch(*budget, *minimum);
                prop_assert_eq!(
                    self.batch.planned().iter().map(|&n| u64::from(n)).sum::<u64>(),
                    u64::from(*budget)
                );
            }
            Op::RecordBatch(raw) => {
                let (t, f, p) = self.stream.realise_as::<N, F>(raw);
                match self.mis.record_batch(&mut self.batch, t, f, &p) {
                    Ok(()) => {
                        self.check_learned(&before, t)?;
                        prop_assert_eq!(self.batch.recorded(t), batch_before.recorded(t) + 1);
                    }
                    Err(_) => {
                        assert_same_state(&before, &self.mis, "record_batch error");
                        prop_assert!(
                            same_bits(&batch_before, &self.batch),
                            "record_batch error changed the batch"
                        );
                    }
                }
            }
            Op::Select(u) => {
                let i = self.mis.select(*u);
                prop_assert!(i < N && self.mis.alpha()[i] > F::ZERO, "u = {u:e} gave {i}");
            }
            Op::Budget(budget, minimum) => {
                let counts = self.mis.sample_budget(*budget, *minimum);
                prop_assert_eq!(counts.iter().map(|&n| u64::from(n)).sum::<u64>(), u64::from(*budget));
            }
            Op::CostBudget(budget) => match self.mis.cost_budget(*budget) {
                Ok(counts) => prop_assert!(spent(&counts, self.mis.config().costs()) <= *budget),
                Err(e) => {
                    if budget.is_finite() && *budget >= F::ZERO {
                        prop_assert_eq!(e, Error::BudgetTooLarge);
                    } else {
                        prop_assert_eq!(e, Error::InvalidBudget);
                    }
                }
            },
        }
        oracle::allocator(&self.mis);
        Ok(())
    }

    /// A successful record/learn added one sample to technique `t` and nothing
    /// else; α, configuration and frozen flag did not move.
    fn check_learned(&self, before: &SampleAllocator<N, F>, t: usize) -> Result<(), TestCaseError> {
        for i in 0..N {
            let expected = before.samples()[i] + u64::from(i == t);
            prop_assert_eq!(self.mis.samples()[i], expected);
        }
        prop_assert_eq!(bits(self.mis.alpha()), bits(before.alpha()));
        prop_assert_eq!(self.mis.config(), before.config());
        prop_assert_eq!(self.mis.is_frozen(), before.is_frozen());
        Ok(())
    }
}

pub(super) fn run_ops<const N: usize, F: TestFloat>(
    config: Config<N, F>,
    stream: Stream,
    ops: &[Op<F>],
) -> Result<World<N, F>, TestCaseError> {
    let mut world = World::new(config, stream);
    oracle::allocator(&world.mis);
    prop_assert_eq!(bits(world.mis.alpha()), bits(Mixture::<N, F>::equal().as_array()));
    for op in ops {
        world.apply(op)?;
    }
    Ok(world)
}

/// One plain (non-property) run of the state machine to show the generators
/// reach the interesting outcomes: if they did not, the invariants above
/// would hold vacuously.
fn reach_every_outcome<F: TestFloat>() {
    let config = Config::<3, F>::new(Rule::MEq).with_warmup(misalloc::Warmup::new(2).unwrap());
    let stream = Stream {
        coefficients: [1.0, -0.5, 2.0],
        example: None,
        scale: 1.0,
    };
    let mut world = World::new(config, stream);
    let ok = |t, u| Raw::<F> {
        technique: t,
        u,
        corrupt: None,
    };
    for k in 0..6 {
        world.apply(&Op::Record(ok(k % 3, 0.1 + 0.1 * k as f64))).unwrap();
    }
    world.apply(&Op::Update).unwrap();
    assert_ne!(bits(world.mis.alpha()), bits(Mixture::<3, F>::equal().as_array()));
    world
        .apply(&Op::Record(Raw {
            corrupt: Some(Corrupt::Pdf(1, F::nan())),
            ..ok(0, 0.5)
        }))
        .unwrap();
    world.apply(&Op::Merge(vec![ok(0, 0.3), ok(2, 0.6)])).unwrap();
    assert_eq!(world.mis.samples(), [3, 2, 3]);
}

test_variants! {
    fn <F>() {
        reach_every_outcome::<F>();
    }
    operation_streams_reach_every_outcome = <f64>;
    operation_streams_reach_every_outcome_f32 = <f32>;
}

proptest_variants! {
    /// After any sequence of operations on any stream, α is valid, and
    /// every operation that failed left the whole state bit-for-bit as it was.
    fn <N, F>(config in config_of::<N, F>(), stream in stream_of::<F>(), ops in ops::<F>(N)) {
        run_ops(config, stream, &ops)?;
    }
    invariants_hold_for_1 = <1, f64>;
    invariants_hold_for_2 = <2, f64>;
    invariants_hold_for_3 = <3, f64>;
    invariants_hold_for_8 = <8, f64>;
    invariants_hold_for_1_f32 = <1, f32>;
    invariants_hold_for_2_f32 = <2, f32>;
    invariants_hold_for_3_f32 = <3, f32>;
    invariants_hold_for_8_f32 = <8, f32>;
}

/// The same operations on the same stream give the same bits.
fn determinism<const N: usize, F: TestFloat>(
    config: Config<N, F>,
    stream: Stream,
    ops: &[Op<F>],
    batch: bool,
) -> Result<(), TestCaseError> {
    let a = run_ops(config, stream, ops)?;
    let b = run_ops(config, stream, ops)?;
    assert_same_state(&a.mis, &b.mis, "determinism");
    if batch {
        prop_assert!(same_bits(&a.batch, &b.batch));
    }
    Ok(())
}

proptest_variants! {
    /// The same operations on the same stream give the same bits (the final
    /// batch compared too for N = 3).
    fn <N, F>(config in config_of::<N, F>(), stream in stream_of::<F>(), ops in ops::<F>(N)) {
        determinism(config, stream, &ops, N == 3)?;
    }
    same_stream_gives_identical_state = <3, f64>;
    same_stream_gives_identical_state_for_8 = <8, f64>;
    same_stream_gives_identical_state_f32 = <3, f32>;
    same_stream_gives_identical_state_for_8_f32 = <8, f32>;
}

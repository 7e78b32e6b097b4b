//! The panic-free proof: calls misalloc's public API, for `f32` and `f64`
//! (features `f32`, `f64`), with inputs the optimiser cannot see
//! (`core::hint::black_box`), in a release build with fat LTO and
//! `panic = "abort"`. The panic handler calls a function that exists nowhere,
//! so the link fails if any panicking branch survives optimisation.
//!
//! With neither feature the binary is the footprint baseline: the same runtime
//! and the same opaque inputs, without the crate. `run.sh` takes the
//! difference of `.text` sizes as the code size of the API.
//!
//! Feature `hot-path` (alone) is the one-sample hot path only, in `f32`:
//! what a firmware that only records, updates, selects and estimates links.
//! Feature `cv-hot-path` (alone) is the same with `ControlVariates` as the
//! estimator.
//!
//! Feature `deliberate-panic` adds an out-of-bounds index; the link must fail.
#![no_std]
#![no_main]

use core::hint::black_box;

use cortex_m_rt::entry;

/// A tiny xorshift generator for `select_rng`.
struct Xorshift(u64);

impl rand_core::TryRng for Xorshift {
    type Error = core::convert::Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        self.try_next_u64().map(|x| (x >> 32) as u32)
    }
    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        Ok(self.0)
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
        for b in dst {
            *b = self.0 as u8;
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
        }
        Ok(())
    }
}

/// Runs `call` out of line, so that the API code it inlines is a function
/// of its own (`panic_never::keep::<..>`), not part of `exercise`;
/// the result goes to `black_box`.
#[cfg(any(feature = "f32", feature = "f64", feature = "hot-path", feature = "cv-hot-path"))]
#[inline(never)]
fn keep<R>(call: impl FnOnce() -> R) {
    black_box(call());
}

/// [`keep`] for a call whose result the probe goes on using.
#[cfg(any(feature = "f32", feature = "f64", feature = "hot-path", feature = "cv-hot-path"))]
#[inline(never)]
fn make<R>(call: impl FnOnce() -> R) -> R {
    black_box(call())
}

#[cfg(any(feature = "f32", feature = "f64"))]
mod api {
    use core::hint::black_box;

    use misalloc::{
        allocate, cost_budget, one_sample_balance, sample_budget, select, select_rng, spent, Batch, Config, Estimate,
        Float, Mixture, Rule, RunningEstimate, RunningMoments, SampleAllocator, TechniqueAccumulator,
        TechniqueSequence,
    };

    use super::{keep, make, Xorshift};

    pub fn f<F: Float>(x: f64) -> F {
        black_box(F::from_f64(x))
    }

    pub fn pdfs<F: Float>() -> [F; 3] {
        black_box([f(0.3), f(0.5), f(0.2)])
    }

    /// The one `f64`-only function.
    #[cfg(feature = "f64")]
    #[inline(never)]
    pub fn f64_only() {
        keep(|| misalloc::unit_interval(black_box(12345)));
    }

    /// Every public function and method, opaque inputs, results kept.
    #[inline(never)]
    pub fn exercise<F: Float>() {
        let technique = black_box(1usize);
        let rule = black_box(Rule::MEq);

        // Config and the allocator's hot path.
        let config = make(|| {
            Config::<3, F>::new(rule)
                .with_costs(black_box([f(1.0), f(6.24), f(3.28)]))
                .with_floor(f(0.01))
                .with_warmup(misalloc::Warmup::new(black_box(4)).unwrap_or_default())
                .with_warmup(misalloc::Warmup::try_from(black_box(4u64)).unwrap_or_default())
                .with_strategy(rule)
        });
        keep(|| config.validate().is_ok());
        keep(|| {
            (
                config.strategy(),
                config.costs(),
                config.floor(),
                config.warmup().samples(),
            )
        });
        let Ok(mut mis) = make(|| SampleAllocator::new(config)) else {
            return;
        };
        let mut other = mis.clone();
        keep(|| mis.record(technique, f(2.0), &pdfs()).ok());
        keep(|| mis.learn(black_box(0), f(1.5), &pdfs()).ok());
        keep(|| {
            (
                mis.adapter().window(),
                mis.adapter().window_count(),
                mis.adapter().is_frozen(),
            )
        });
        keep(|| other.record(black_box(2), f(0.5), &pdfs()).ok());
        keep(|| other.take_estimate());
        let mut batch = make(|| mis.plan_batch(black_box(64), black_box(2)));
        keep(|| mis.record_batch(&mut batch, technique, f(1.0), &pdfs()).ok());
        for rule in misalloc::Strategy::ALL {
            let config = make(|| config.with_strategy(black_box(rule)));
            if let Ok(mut state) = make(|| SampleAllocator::new(config)) {
                keep(|| state.merge(black_box(&mis)).ok());
                keep(|| state.update());
            }
        }
        keep(|| mis.update());
        keep(|| mis.merge(black_box(&other)).ok());
        keep(|| mis.freeze());
        keep(|| mis.is_frozen());
        keep(|| mis.unfreeze());
        keep(|| mis.select(f(0.4)));
        let mut rng = Xorshift(black_box(0x1234_5678_9abc_def0));
        keep(|| mis.select_rng(&mut rng));
        keep(|| mis.sample_budget(black_box(100), black_box(3)));
        keep(|| mis.cost_budget(f(500.0)).ok());
        keep(|| mis.estimate());
        keep(|| (mis.config(), mis.mixture(), mis.alpha(), mis.samples()));
        keep(|| mis.technique(technique).map(|t| t.count()));
        keep(|| mis.moments(technique));

        // The pure functions.
        let moments = make(|| core::array::from_fn::<_, 3, _>(|t| mis.moments(t).unwrap_or_default()));
        keep(|| allocate(rule, black_box(&moments), config.costs(), f(0.01)).ok());
        let Ok(mixture) = make(|| Mixture::<3, F>::from_weights(black_box([f(1.0), f(2.0), f(3.0)]))) else {
            return;
        };
        keep(|| mixture.with_floor(f(0.05)).ok());
        keep(|| (mixture.get(technique), mixture.density(&pdfs()), mixture.as_array()));
        keep(|| Mixture::<3, F>::equal());
        keep(|| one_sample_balance(&mixture, technique, f(1.0), &pdfs()).ok());
        keep(|| select(&mixture, f(0.7)));
        keep(|| select_rng(&mixture, &mut rng));
        keep(|| F::unit_interval(black_box(u64::MAX)));
        keep(|| sample_budget(&mixture, black_box(1000), black_box(10)));
        keep(|| cost_budget(&mixture, config.costs(), f(1000.0)).ok());
        keep(|| spent(&black_box([1, 2, 3]), config.costs()));

        // Batches and estimates.
        let mut batch = make(|| Batch::<3, F>::new(black_box([2, 2, 2])));
        for t in 0..3 {
            keep(|| batch.record(black_box(t), f(1.0), &pdfs()).ok());
        }
        keep(|| (batch.planned(), batch.recorded(technique), batch.is_complete()));
        let balance = make(|| batch.balance());
        keep(|| batch.equal_weights().ok());
        let mut run = make(RunningEstimate::<F>::new);
        if let Ok(e) = balance {
            keep(|| run.add(&e).ok());
        }
        keep(|| {
            run.add(black_box(&Estimate {
                value: f(1.0),
                standard_error: f(0.1),
                samples: 10,
            }))
            .ok()
        });
        let other_run = run.clone();
        keep(|| run.merge(&other_run).ok());
        keep(|| (run.estimate().map(|e| e.variance()), run.batches()));

        // Accumulators.
        let mut moments = make(RunningMoments::<F>::new);
        keep(|| moments.push(f(1.0)).ok());
        keep(|| moments.pushed(f(2.0)).ok());
        let copy = moments.clone();
        keep(|| moments.merge(&copy).ok());
        keep(|| moments.merged(&copy).ok());
        keep(|| (moments.count(), moments.mean(), moments.sum_sq_dev()));
        keep(|| (moments.variance(), moments.mean_square(), moments.standard_error()));
        let acc = make(TechniqueAccumulator::<F>::new);
        let acc = make(|| acc.pushed(f(1.0), f(2.0)).unwrap_or(acc));
        keep(|| acc.merged(&acc).ok());
        keep(|| (acc.count(), acc.balance_stream(), acc.own_stream(), acc.moments()));

        // The deterministic sequence.
        let mut sequence = make(|| TechniqueSequence::new(mixture));
        keep(|| sequence.next_technique());
        keep(|| sequence.next());
        keep(|| sequence.restart(black_box(mixture)));
        keep(|| (sequence.mixture(), sequence.counts(), sequence.steps()));

        keep(|| mis.fork());
        super::estimators::exercise::<F>(config, &mixture);
    }
}

/// The other estimators: `ControlVariates` (as a state's estimator, in a
/// batch and alone, and the regression) and `PrecisionWeighted`; and the
/// forgetting memory (`Forgetting`, alone and with `ControlVariates`); each
/// entry point called once, as in [`api::exercise`].
#[cfg(any(feature = "f32", feature = "f64"))]
mod estimators {
    use core::hint::black_box;

    use misalloc::{
        fit_control_variates, Batch, CoMoments, Config, ControlVariates, Estimator, Float, Forgetting, HalfLife,
        Memory, Mixture, PrecisionWeighted, SampleAllocator,
    };

    use super::api::{f, pdfs};
    use super::{keep, make};

    #[inline(never)]
    pub fn exercise<F: Float>(config: Config<3, F>, mixture: &Mixture<3, F>) {
        let technique = black_box(1usize);
        let Ok(mut cv) = make(|| SampleAllocator::<3, F, ControlVariates<3, F>>::with_estimator(config)) else {
            return;
        };
        let other = cv.fork();
        keep(|| cv.record(technique, f(2.0), &pdfs()).ok());
        keep(|| cv.learn(black_box(0), f(1.5), &pdfs()).ok());
        let mut batch = make(|| cv.plan_batch(black_box(64), black_box(2)));
        keep(|| cv.record_batch(&mut batch, technique, f(1.0), &pdfs()).ok());
        let mut controlled = make(|| cv.plan_controlled_batch(black_box(64), black_box(2)));
        keep(|| cv.record_batch(&mut controlled, technique, f(1.0), &pdfs()).ok());
        keep(|| (controlled.controlled().ok(), controlled.balance().ok()));
        keep(|| controlled.control_variates().count());
        for rule in misalloc::Strategy::ALL {
            let config = make(|| config.with_strategy(black_box(rule)));
            if let Ok(mut state) = make(|| SampleAllocator::<3, F, ControlVariates<3, F>>::with_estimator(config)) {
                keep(|| state.merge(black_box(&cv)).ok());
                keep(|| state.update());
            }
        }
        keep(|| cv.merge(black_box(&other)).ok());
        keep(|| cv.update());
        keep(|| cv.estimate());
        keep(|| cv.estimator().estimate());

        // ControlVariates alone and the regression.
        let mut alone = make(ControlVariates::<3, F>::new);
        for x in [f(2.0), f(1.0)] {
            keep(|| alone.push(x, mixture.as_array(), &pdfs()).ok());
        }
        let copy = alone.clone();
        keep(|| alone.merged(&copy).ok());
        keep(|| (alone.count(), alone.ratio_stream().mean(), alone.co_moments()));
        keep(|| alone.fit());
        keep(|| alone.estimate());
        keep(|| ControlVariates::<3, F>::default().count());
        let moments = make(|| CoMoments::<3, F> {
            count: black_box(10),
            y_mean: f(2.0),
            y_sum_sq_dev: f(3.0),
            z_mean: black_box([f(0.1), f(-0.1), f(0.0)]),
            z_sum_sq_dev: black_box([
                [f(1.0), f(0.2), f(0.1)],
                [f(0.2), f(1.0), f(0.3)],
                [f(0.1), f(0.3), f(1.0)],
            ]),
            zy_sum_dev: black_box([f(0.5), f(0.4), f(0.3)]),
        });
        keep(|| fit_control_variates(&moments).ok());
        let mut direct = make(|| Batch::<3, F, ControlVariates<3, F>>::with_controls(black_box([1, 1, 1])));
        for t in 0..3 {
            keep(|| direct.record(black_box(t), f(1.0), &pdfs()).ok());
        }
        keep(|| direct.controlled().ok());

        // Precision-weighted epochs.
        let Ok(mut pw) = make(|| SampleAllocator::<3, F, PrecisionWeighted<F>>::with_estimator(config)) else {
            return;
        };
        let pw_other = pw.fork();
        keep(|| pw.record(technique, f(2.0), &pdfs()).ok());
        keep(|| pw.update());
        keep(|| pw.merge(black_box(&pw_other)).ok());
        keep(|| pw.estimate());
        let epochs = make(PrecisionWeighted::<F>::new);
        let epochs = make(|| epochs.pushed(f(1.0)).unwrap_or_default());
        keep(|| (epochs.count(), epochs.open_epoch().count()));
        keep(|| Estimator::<3, F>::estimate(&epochs));

        // The forgetting memory.
        let Ok(half_life) = make(|| HalfLife::new(black_box(10_000))) else {
            return;
        };
        keep(|| half_life.retention::<F>());
        for rule in misalloc::Strategy::ALL {
            let config = make(|| config.with_strategy(black_box(rule)));
            let Ok(mut tracking) = make(|| SampleAllocator::with_memory(config, Forgetting::<3, F>::new(half_life)))
            else {
                return;
            };
            let fork = tracking.fork();
            keep(|| tracking.record(technique, f(2.0), &pdfs()).ok());
            keep(|| tracking.learn(black_box(0), f(1.5), &pdfs()).ok());
            let mut batch = make(|| tracking.plan_batch(black_box(64), black_box(2)));
            keep(|| tracking.record_batch(&mut batch, technique, f(1.0), &pdfs()).ok());
            keep(|| tracking.merge(black_box(&fork)).ok());
            keep(|| tracking.update());
            keep(|| tracking.take_estimate());
            keep(|| tracking.moments(black_box(1)));
            keep(|| {
                tracking
                    .memory()
                    .technique(black_box(1))
                    .map(|t| (t.weight(), t.effective_samples(), t.moments()))
            });
        }
        let Ok(mut both) = make(|| {
            SampleAllocator::<3, F, ControlVariates<3, F>, Forgetting<3, F>>::with_estimator_and_memory(
                config,
                Forgetting::new(half_life),
            )
        }) else {
            return;
        };
        keep(|| both.record(technique, f(2.0), &pdfs()).ok());
        keep(|| both.update());
        keep(|| both.take_estimate());
    }
}

/// The one-sample hot path a typical firmware links, and nothing else:
/// configure, record, update, select and read the estimate, in `f32`
/// (feature `hot-path`; measured alone, for the footprint table).
#[cfg(feature = "hot-path")]
mod hot {
    use core::hint::black_box;

    use misalloc::{Config, Rule, SampleAllocator};

    use super::{keep, make, Xorshift};

    #[inline(never)]
    pub fn exercise() {
        let config = make(|| Config::<3, f32>::new(black_box(Rule::MEq)));
        let Ok(mut mis) = make(|| SampleAllocator::new(config)) else {
            return;
        };
        let mut rng = Xorshift(black_box(0x1234_5678_9abc_def0));
        let technique = make(|| mis.select_rng(&mut rng));
        keep(|| mis.record(technique, black_box(2.0), &black_box([0.3, 0.5, 0.2])).ok());
        keep(|| mis.update());
        keep(|| mis.estimate());
    }
}

/// [`hot`] with `ControlVariates` as the estimator (feature `cv-hot-path`).
#[cfg(feature = "cv-hot-path")]
mod hot_cv {
    use core::hint::black_box;

    use misalloc::{Config, ControlVariates, Rule, SampleAllocator};

    use super::{keep, make, Xorshift};

    #[inline(never)]
    pub fn exercise() {
        let config = make(|| Config::<3, f32>::new(black_box(Rule::MEq)));
        let Ok(mut mis) = make(|| SampleAllocator::<3, f32, ControlVariates<3, f32>>::with_estimator(config)) else {
            return;
        };
        let mut rng = Xorshift(black_box(0x1234_5678_9abc_def0));
        let technique = make(|| mis.select_rng(&mut rng));
        keep(|| mis.record(technique, black_box(2.0), &black_box([0.3, 0.5, 0.2])).ok());
        keep(|| mis.update());
        keep(|| mis.estimate());
    }
}

#[entry]
fn main() -> ! {
    #[cfg(feature = "f32")]
    api::exercise::<f32>();
    #[cfg(feature = "f64")]
    {
        api::exercise::<f64>();
        api::f64_only();
    }
    #[cfg(feature = "hot-path")]
    hot::exercise();
    #[cfg(feature = "cv-hot-path")]
    hot_cv::exercise();
    #[cfg(feature = "deliberate-panic")]
    black_box(black_box(&[1u8][..])[black_box(5)]);
    black_box(Xorshift(black_box(1)));
    loop {
        core::hint::spin_loop();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    extern "Rust" {
        fn __misalloc_must_not_panic() -> !;
    }
    // SAFETY: never called; the symbol does not exist, so this only links if
    // the optimiser removed every path to the panic handler.
    unsafe { __misalloc_must_not_panic() }
}

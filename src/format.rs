//! `defmt::Format` for the state types (the `defmt` feature), for firmware
//! logs: each prints what its public getters report, `f32` and `f64` alike.
//! The plain enums and values (`Error`, `Strategy`, `Rule`, `Update`,
//! `Warmup`, `HalfLife`, `Estimate`, `TechniqueMoments`, the checkpoint
//! `Header`) derive it where they are defined.

use defmt::{write, Format, Formatter};

use crate::accumulator::{RunningMoments, TechniqueAccumulator};
use crate::adapter::Adapter;
use crate::allocator::SampleAllocator;
use crate::config::Config;
use crate::control::ControlVariates;
use crate::epochs::PrecisionWeighted;
use crate::estimator::Estimator;
use crate::estimators::{Batch, BatchControls, RunningEstimate};
use crate::float::Float;
use crate::forgetting::{DecayingAccumulator, Forgetting};
use crate::memory::{Cumulative, Memory};
use crate::mixture::Mixture;
use crate::sequence::TechniqueSequence;

impl<const N: usize, F: Float> Format for Config<N, F> {
    fn format(&self, f: Formatter<'_>) {
        write!(
            f,
            "Config {{ strategy: {}, costs: {}, floor: {}, warmup: {} }}",
            self.strategy, self.costs, self.floor, self.warmup
        );
    }
}

impl<const N: usize, F: Float> Format for Mixture<N, F> {
    fn format(&self, f: Formatter<'_>) {
        write!(f, "Mixture {{ alpha: {} }}", self.alpha);
    }
}

impl<F: Float> Format for RunningMoments<F> {
    fn format(&self, f: Formatter<'_>) {
        write!(
            f,
            "RunningMoments {{ count: {}, mean: {}, sum_sq_dev: {} }}",
            self.count(),
            self.mean,
            self.sum_sq_dev
        );
    }
}

impl<F: Float> Format for TechniqueAccumulator<F> {
    fn format(&self, f: Formatter<'_>) {
        let (eq, own) = (self.balance_stream(), self.own_stream());
        write!(
            f,
            "TechniqueAccumulator {{ count: {}, balance: ({}, {}), own: ({}, {}) }}",
            self.count(),
            eq.mean(),
            eq.sum_sq_dev(),
            own.mean(),
            own.sum_sq_dev()
        );
    }
}

impl<F: Float> Format for DecayingAccumulator<F> {
    fn format(&self, f: Formatter<'_>) {
        write!(
            f,
            "DecayingAccumulator {{ count: {}, weight: {}, square_weight: {}, balance: ({}, {}), own: ({}, {}) }}",
            self.count(),
            self.weight,
            self.square_weight,
            self.mean_eq,
            self.sum_sq_dev_eq,
            self.mean_own,
            self.sum_sq_dev_own
        );
    }
}

impl<const N: usize, F: Float> Format for Cumulative<N, F> {
    fn format(&self, f: Formatter<'_>) {
        write!(f, "Cumulative {{ techniques: {} }}", self.techniques);
    }
}

impl<const N: usize, F: Float> Format for Forgetting<N, F> {
    fn format(&self, f: Formatter<'_>) {
        write!(
            f,
            "Forgetting {{ half_life: {}, retention: {}, techniques: {} }}",
            self.half_life, self.retention, self.techniques
        );
    }
}

impl<const N: usize, F: Float> Format for Adapter<N, F> {
    fn format(&self, f: Formatter<'_>) {
        write!(
            f,
            "Adapter {{ window: {}, window_count: {}, frozen: {}, scale: {} }}",
            self.window,
            self.window_count,
            self.is_frozen(),
            self.scale().exponent()
        );
    }
}

impl<const N: usize, F: Float> Format for ControlVariates<N, F> {
    fn format(&self, f: Formatter<'_>) {
        write!(
            f,
            "ControlVariates {{ y: {}, z_mean: {}, zy_sum_dev: {} }}",
            self.y, self.z_mean, self.zy_sum_dev
        );
    }
}

impl<F: Float> Format for PrecisionWeighted<F> {
    fn format(&self, f: Formatter<'_>) {
        write!(
            f,
            "PrecisionWeighted {{ open: {}, closed: {}, mean: {}, variance: {} }}",
            self.open,
            self.closed.into(),
            self.mean,
            self.variance
        );
    }
}

impl<F: Float> Format for RunningEstimate<F> {
    fn format(&self, f: Formatter<'_>) {
        write!(
            f,
            "RunningEstimate {{ samples: {}, batches: {}, weighted_sum: {} }}",
            self.samples, self.batches, self.weighted_sum
        );
    }
}

impl<const N: usize, F: Float> Format for TechniqueSequence<N, F> {
    fn format(&self, f: Formatter<'_>) {
        write!(
            f,
            "TechniqueSequence {{ mixture: {}, counts: {}, steps: {} }}",
            self.mixture, self.counts, self.steps
        );
    }
}

impl<const N: usize, F: Float, C: BatchControls<N, F>> Format for Batch<N, F, C> {
    fn format(&self, f: Formatter<'_>) {
        write!(
            f,
            "Batch {{ planned: {}, balance: {}, equal_weights: {} }}",
            self.planned, self.balance, self.equal_weights
        );
    }
}

impl<const N: usize, F: Float, E: Estimator<N, F> + Format, M: Memory<N, F> + Format> Format
    for SampleAllocator<N, F, E, M>
{
    fn format(&self, f: Formatter<'_>) {
        write!(
            f,
            "SampleAllocator {{ config: {}, memory: {}, mixture: {}, estimator: {}, adapter: {} }}",
            self.config, self.techniques, self.mixture, self.estimator, self.adapter
        );
    }
}

//! Monte Carlo checks against SPEC §6's exact values: convergence of the
//! adaptive α, unbiasedness and honest standard errors, the variances at a
//! fixed α, the learned moments, the heavy tail, the reference tables, and
//! tracking an integrand that changes (the forgetting memory).

mod control_variates;
mod convergence;
mod heavy_tail;
mod online_moments;
mod reference;
mod span_coverage;
mod tracking;
mod unbiased;
mod variance;

//! Realistic sample streams, and their corruption.

use std::fmt::Debug;

use misalloc_support::spec;
use proptest::prelude::*;

use super::float::TestFloat;
use super::values::open_unit;

/// The integrand of a stream: a quadratic `c0 + c1 x + c2 x²` on `[0, 1]` with
/// techniques `p_k(x) = (k + 1) x^k`, or (for `N = 3`) a SPEC §6 example with
/// its three techniques. `scale` multiplies `f`. Values are computed in `f64`
/// and, for an `f32` state, rounded to `f32` once, as a caller with `f64`
/// samplers would pass them.
#[derive(Clone, Copy, Debug)]
pub(super) struct Stream {
    pub(super) coefficients: [f64; 3],
    pub(super) example: Option<usize>,
    pub(super) scale: f64,
}

impl Stream {
    pub(super) fn with_scale(self, scale: f64) -> Self {
        Stream { scale, ..self }
    }

    /// Technique `k` draws a point from `u ∈ (0, 1)`; returns `f` and every pdf there.
    fn sample<const N: usize>(&self, k: usize, u: f64) -> (f64, [f64; N]) {
        match self.example {
            Some(e) if N == 3 => {
                let example = spec::Example::ALL[e];
                let x = spec::sample(k, u);
                let p = spec::pdfs(x);
                (self.scale * example.f(x), core::array::from_fn(|i| p[i]))
            }
            _ => {
                let x = u.powf(1.0 / (k as f64 + 1.0));
                let [c0, c1, c2] = self.coefficients;
                let f = c0 + c1 * x + c2 * x * x;
                (
                    self.scale * f,
                    core::array::from_fn(|i| (i as f64 + 1.0) * x.powi(i as i32)),
                )
            }
        }
    }

    pub(super) fn realise<const N: usize>(&self, raw: &Raw) -> (usize, f64, [f64; N]) {
        self.realise_as::<N, f64>(raw)
    }

    /// The sample in the state's float type, with its corruption applied.
    pub(super) fn realise_as<const N: usize, F: TestFloat>(&self, raw: &Raw<F>) -> (usize, F, [F; N]) {
        let (f, pdfs) = self.sample::<N>(raw.technique, raw.u);
        let (mut f, mut pdfs) = (F::from_f64(f), pdfs.map(F::from_f64));
        let mut technique = raw.technique;
        match raw.corrupt {
            None => {}
            Some(Corrupt::F(v)) => f = v,
            Some(Corrupt::Pdf(k, v)) => pdfs[k % N] = v,
            Some(Corrupt::Index(i)) => technique = i,
        }
        (technique, f, pdfs)
    }
}

fn coefficient() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 4 => -2.0..2.0f64]
}

/// A stream whose values stay far from the magnitude limits.
pub(super) fn moderate_stream() -> impl Strategy<Value = Stream> {
    (proptest::array::uniform3(coefficient()), prop::option::of(0..3usize)).prop_map(|(coefficients, example)| Stream {
        coefficients,
        example,
        scale: 1.0,
    })
}

/// A stream at any scale, including ones that reach the overflow limits: the
/// extreme scales of `F` ([`TestFloat::edge_scale`]).
pub(super) fn stream_of<F: TestFloat>() -> impl Strategy<Value = Stream> {
    let scale = prop_oneof![
        6 => Just(1.0),
        1 => Just(-1.0),
        1 => (-40i32..40).prop_map(|e| 2f64.powi(e)),
        1 => F::edge_scale(),
    ];
    (moderate_stream(), scale).prop_map(|(s, scale)| s.with_scale(scale))
}

#[derive(Clone, Copy, Debug)]
pub(super) enum Corrupt<F = f64> {
    F(F),
    Pdf(usize, F),
    Index(usize),
}

/// One sample as drawn: technique, uniform number, and possibly one field
/// replaced by a wild value (or an out-of-range technique index).
#[derive(Clone, Copy, Debug)]
pub(super) struct Raw<F = f64> {
    pub(super) technique: usize,
    pub(super) u: f64,
    pub(super) corrupt: Option<Corrupt<F>>,
}

pub(super) fn raw_of<F: TestFloat>(n: usize, corrupt_probability: f64) -> impl Strategy<Value = Raw<F>> {
    let corrupt = prop_oneof![
        1 => F::wild().prop_map(Corrupt::F),
        2 => (0..n, F::wild()).prop_map(|(k, v)| Corrupt::Pdf(k, v)),
        1 => prop_oneof![n..n + 3, Just(usize::MAX)].prop_map(Corrupt::Index),
    ];
    (0..n, open_unit(), prop::option::weighted(corrupt_probability, corrupt)).prop_map(|(technique, u, corrupt)| Raw {
        technique,
        u,
        corrupt,
    })
}

pub(super) fn clean_raw(n: usize) -> impl Strategy<Value = Raw> {
    clean_raw_of::<f64>(n)
}

pub(super) fn clean_raw_of<F: TestFloat>(n: usize) -> impl Strategy<Value = Raw<F>> {
    (0..n, open_unit()).prop_map(|(technique, u)| Raw {
        technique,
        u,
        corrupt: None,
    })
}

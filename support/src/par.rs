//! `into_par_iter` and `par_iter` for the paper experiment: rayon's with the
//! `rayon` feature (the paper demo turns it on), plain sequential iterators
//! without it (the test suite, which so builds no rayon). Every run has a seed
//! of its own and results are collected in order, so both give the same bits.

#[cfg(feature = "rayon")]
pub use rayon::prelude::*;

/// `into_par_iter()` as `into_iter()`.
#[cfg(not(feature = "rayon"))]
pub trait IntoParallelIterator: IntoIterator + Sized {
    /// The sequential iterator.
    fn into_par_iter(self) -> Self::IntoIter {
        self.into_iter()
    }
}

#[cfg(not(feature = "rayon"))]
impl<I: IntoIterator> IntoParallelIterator for I {}

/// `par_iter()` as `iter()`.
#[cfg(not(feature = "rayon"))]
pub trait ParallelSlice<T> {
    /// The sequential iterator.
    fn par_iter(&self) -> core::slice::Iter<'_, T>;
}

#[cfg(not(feature = "rayon"))]
impl<T> ParallelSlice<T> for [T] {
    fn par_iter(&self) -> core::slice::Iter<'_, T> {
        self.iter()
    }
}

//! The parallel demonstration's round loop, as a library so that its binary
//! and its test run the same code.

pub mod rounds;

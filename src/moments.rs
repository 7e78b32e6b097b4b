//! The per-technique quantities every rule is a function of ([mathematics §2](crate::mathematics)).

/// The moments of one technique, exact (from quadrature) or estimated (from
/// [`crate::TechniqueAccumulator::moments`]).
///
/// With `S = Σ_k p_k`, all are expectations over `x ~ p_i`:
///
/// | field | definition | paper |
/// |---|---|---|
/// | `mu_eq` | `∫ p_i f / S` | eq. 18 |
/// | `sigma_eq` | `√(M²_eq − μ²_eq)` | eq. 17 |
/// | `m_eq` | `√(∫ p_i f² / S²)` | eq. 45 |
/// | `mu` | `∫_{p_i>0} f` | |
/// | `second_moment` | `m² = ∫_{p_i>0} f² / p_i` | §6 |
/// | `variance` | `v = m² − μ²` | |
///
/// Rules read only the fields they need. Those must not be NaN, and all but
/// `mu_eq` and `mu` must be `≥ 0`; `+∞` is allowed and means what its limit
/// means (an infinite second moment gives zero weight under `1/m²`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TechniqueMoments<F = f64> {
    /// `μ_i,eq`, the mean of `f/S` under `p_i`.
    pub mu_eq: F,
    /// `σ_i,eq`, the standard deviation of `f/S` under `p_i`.
    pub sigma_eq: F,
    /// `M_i,eq`, the root mean square of `f/S` under `p_i`.
    pub m_eq: F,
    /// `μ_i`, the mean of `f/p_i` under `p_i`.
    pub mu: F,
    /// `m²_i`, the mean of `(f/p_i)²` under `p_i`.
    pub second_moment: F,
    /// `v_i`, the variance of `f/p_i` under `p_i`.
    pub variance: F,
}

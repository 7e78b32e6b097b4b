//! What moves `α`: a closed-form [`Rule`] of the learned moments, or the
//! sample-driven optimiser of the optimal mixture.

use core::fmt;

use crate::rules::Rule;

/// How a [`crate::SampleAllocator`] recomputes `α` on
/// [`crate::SampleAllocator::update`].
///
/// A [`Rule`] is a pure function of the techniques' moments and costs
/// ([`crate::allocate`]); [`Strategy::Optimal`] is not: it steps towards the
/// minimum-variance mixture from gradient terms that the allocator gathers
/// from its samples ([`crate::optimal_step`]; [mathematics
/// §7](crate::mathematics)). A `Rule` converts into a `Strategy`, so
/// `Config::new(Rule::MEq)` and `Config::new(Strategy::Optimal)` both work.
///
/// ```
/// use misalloc::{Config, Rule, SampleAllocator, Strategy};
/// let by_rule = SampleAllocator::<3>::new(Config::new(Rule::MEq))?;
/// let optimal = SampleAllocator::<3>::new(Config::new(Strategy::Optimal))?;
/// assert_eq!(by_rule.config().strategy(), Strategy::Rule(Rule::MEq));
/// assert_eq!(format!("{:?}", optimal.config().strategy()), "Optimal");
/// # Ok::<(), misalloc::Error>(())
/// ```
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Strategy {
    /// A closed-form rule of the moments.
    Rule(Rule),
    /// The minimum-variance one-sample mixture (with costs: minimum
    /// `(Σ α_i c_i) · V1`), approached by one multiplicative step per update.
    /// The optimum is proven (a convex objective); the steps with estimated
    /// gradients are heuristic.
    Optimal,
    /// The classic multichannel update of Kleiss & Pittau (1994),
    /// `α_i ∝ α_i √W_i` from the same gradient window as [`Strategy::Optimal`]
    /// (`W_i = Ĝ_i`, started anew at every update), for comparison
    /// ([`crate::multichannel_step`]). Costs play no part.
    KleissPittau,
}

impl Strategy {
    /// Every strategy: each rule of [`Rule::ALL`], then [`Strategy::Optimal`]
    /// and [`Strategy::KleissPittau`].
    pub const ALL: [Strategy; 8] = {
        let mut all = [Strategy::KleissPittau; 8];
        // Evaluated at compile time: an index out of range is a build error.
        #[allow(clippy::indexing_slicing)]
        {
            all[Rule::ALL.len()] = Strategy::Optimal;
        }
        let mut k = 0;
        while k < Rule::ALL.len() {
            // Evaluated at compile time: an index out of range is a build error.
            #[allow(clippy::indexing_slicing)]
            {
                all[k] = Strategy::Rule(Rule::ALL[k]);
            }
            k += 1;
        }
        all
    };
}

impl From<Rule> for Strategy {
    fn from(rule: Rule) -> Self {
        Strategy::Rule(rule)
    }
}

/// As the rule's own name (`MEq`), `Optimal` or `KleissPittau`: the names reports print.
impl fmt::Debug for Strategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Strategy::Rule(rule) => fmt::Debug::fmt(rule, f),
            Strategy::Optimal => f.write_str("Optimal"),
            Strategy::KleissPittau => f.write_str("KleissPittau"),
        }
    }
}

//! Part `K` of `N` of a study, for running one study on several machines
//! (`speedbump study --shard K/N`, then `speedbump merge`).

use crate::study::{Case, Study};

/// Part `index` of `count` of a study: cases `index`, `index + count`, `index + 2·count`, ...
/// (`speedbump study --shard K/N`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// Shard `index` of `count`; `None` unless `index < count`.
    ///
    /// ```
    /// use speedbump::run::Shard;
    /// assert_eq!(Shard::new(1, 4).map(|s| (s.index(), s.count())), Some((1, 4)));
    /// assert!(Shard::new(4, 4).is_none());
    /// ```
    pub fn new(index: usize, count: usize) -> Option<Self> {
        (index < count).then_some(Self { index, count })
    }

    /// `K` of `K/N`.
    pub fn index(&self) -> usize {
        self.index
    }

    /// `N` of `K/N`.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The shard's cases of `study`, in case order.
    pub fn cases(&self, study: &Study) -> Vec<Case> {
        study
            .cases()
            .into_iter()
            .filter(|c| c.index % self.count == self.index)
            .collect()
    }
}

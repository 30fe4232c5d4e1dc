//! Ranking demonstrations by registration cost (paper §4, eq. 12), one scene against many
//! demonstrations in parallel, reusing each demonstration's precomputed [`TpsBasis`].
//!
//! [`TpsBasis`]: crate::TpsBasis

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::rpm::{register_prepared, PreparedCloud, RegistrationCost, RpmParams};

/// Registration cost of a demonstration cloud against a scene, with the cost setting.
///
/// # Returns
/// The cost terms; `total` is the ranking key (lower is nearer).
pub fn registration_cost(
    demo: &[[f64; 3]],
    scene: &[[f64; 3]],
    params: &RpmParams,
) -> Result<RegistrationCost> {
    let d = PreparedCloud::for_params("demo cloud", demo, params)?;
    let s = PreparedCloud::for_params("scene cloud", scene, params)?;
    Ok(register_prepared(&d, &s, params)?.cost)
}

/// One entry of a ranking.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RankedDemo {
    /// Index of the demonstration in the ranker.
    pub index: usize,
    /// Its registration cost terms.
    pub cost: RegistrationCost,
}

/// A library of demonstrations prepared once for repeated nearest-demo queries.
#[derive(Debug, Clone)]
pub struct DemoRanker {
    params: RpmParams,
    demos: Vec<PreparedCloud>,
}

impl DemoRanker {
    /// Prepares every demonstration cloud (in parallel).
    ///
    /// # Errors
    /// The first demonstration that cannot be prepared, by index.
    pub fn new(demos: &[Vec<[f64; 3]>], params: RpmParams) -> Result<Self> {
        params.validate()?;
        let demos = demos
            .par_iter()
            .map(|d| PreparedCloud::for_params("demo cloud", d, &params))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self { params, demos })
    }

    /// Number of demonstrations.
    pub fn len(&self) -> usize {
        self.demos.len()
    }

    /// True if there are none.
    pub fn is_empty(&self) -> bool {
        self.demos.is_empty()
    }

    /// The parameters used.
    pub fn params(&self) -> &RpmParams {
        &self.params
    }

    /// Ranks every demonstration against `scene`, cheapest first.
    ///
    /// # Returns
    /// All demonstrations sorted by `cost.total` (ties by index).
    pub fn rank(&self, scene: &[[f64; 3]]) -> Result<Vec<RankedDemo>> {
        let s = PreparedCloud::for_params("scene cloud", scene, &self.params)?;
        let mut out = self
            .demos
            .par_iter()
            .enumerate()
            .map(|(index, d)| {
                register_prepared(d, &s, &self.params).map(|r| RankedDemo {
                    index,
                    cost: r.cost,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        out.sort_by(|a, b| {
            a.cost
                .total
                .total_cmp(&b.cost.total)
                .then(a.index.cmp(&b.index))
        });
        Ok(out)
    }
}

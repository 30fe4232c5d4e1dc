//! The convex subproblem: a sparse QP `min ½xᵀPx + qᵀx  s.t.  A x + s = b, s ∈ {0}ᵐ¹ × ℝ₊ᵐ²`
//! assembled row by row and handed to Clarabel (interior point, sparse LDLᵀ).
//!
//! Rows are added in increasing order, so a stable counting sort by column gives the CSC
//! matrix directly (rows ascending in every column) in O(nnz).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// A Clarabel solver kept between QPs of the same sparsity pattern: consecutive SCO
/// subproblems usually differ only in values (new linearization, trust-region size,
/// penalty), so the setup (equilibration, symbolic factorization) is done once and the data
/// updated in place.
#[derive(Default)]
pub struct QpCache {
    solver: Option<DefaultSolver<f64>>,
    /// (n, n_eq, n_ineq, P colptr, P rowval, A colptr, A rowval) of the cached solver.
    pattern: Option<Pattern>,
    /// How many solves reused the cached setup.
    pub reused: usize,
}

type Pattern = (
    usize,
    usize,
    usize,
    Vec<usize>,
    Vec<usize>,
    Vec<usize>,
    Vec<usize>,
);

impl std::fmt::Debug for QpCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpCache")
            .field("cached", &self.solver.is_some())
            .field("reused", &self.reused)
            .finish()
    }
}

/// A QP under construction.
#[derive(Debug, Clone, Default)]
pub struct QpBuilder {
    n: usize,
    /// Upper triangle of P as (row, col, value), any order.
    p: Vec<(usize, usize, f64)>,
    q: Vec<f64>,
    a_row: Vec<usize>,
    a_col: Vec<usize>,
    a_val: Vec<f64>,
    b: Vec<f64>,
    n_eq: usize,
    n_ineq: usize,
}

impl QpBuilder {
    /// A QP over `n` variables with linear cost `q` (length n).
    pub fn new(n: usize, q: Vec<f64>) -> Self {
        Self {
            n,
            q,
            ..Default::default()
        }
    }

    /// Adds `value` to P at (row, col), `row ≤ col` (upper triangle).
    pub fn add_p(&mut self, row: usize, col: usize, value: f64) {
        self.p.push((row.min(col), row.max(col), value));
    }

    /// Adds the equality row `Σ aᵢ x_{iᵢ} = rhs`. All equalities must come before the first
    /// inequality.
    pub fn eq(&mut self, entries: impl IntoIterator<Item = (usize, f64)>, rhs: f64) {
        debug_assert_eq!(self.n_ineq, 0);
        self.row(entries, rhs);
        self.n_eq += 1;
    }

    /// Adds the inequality row `Σ aᵢ x_{iᵢ} ≤ rhs`.
    pub fn le(&mut self, entries: impl IntoIterator<Item = (usize, f64)>, rhs: f64) {
        self.row(entries, rhs);
        self.n_ineq += 1;
    }

    fn row(&mut self, entries: impl IntoIterator<Item = (usize, f64)>, rhs: f64) {
        let r = self.b.len();
        // Zeros are kept: the sparsity pattern must not depend on the values, so that a
        // cached solver can be updated in place.
        for (c, v) in entries {
            self.a_row.push(r);
            self.a_col.push(c);
            self.a_val.push(v);
        }
        self.b.push(rhs);
    }

    /// The number of constraint rows so far.
    pub fn rows(&self) -> usize {
        self.b.len()
    }

    /// Solves the QP, reusing `cache`'s solver when the sparsity pattern is unchanged.
    ///
    /// # Returns
    /// The primal solution.
    ///
    /// # Errors
    /// A message naming Clarabel's status when it is neither solved nor almost solved.
    pub fn solve(self, cache: &mut QpCache) -> Result<Vec<f64>, String> {
        let n = self.n;
        let m = self.b.len();
        // P: sort the triplets by (col, row) and sum duplicates.
        let mut p = self.p;
        p.sort_unstable_by_key(|&(r, c, _)| (c, r));
        let mut p_colptr = vec![0usize; n + 1];
        let mut p_row = Vec::with_capacity(p.len());
        let mut p_val: Vec<f64> = Vec::with_capacity(p.len());
        let mut last: Option<(usize, usize)> = None;
        for (r, c, v) in p {
            if last == Some((r, c)) {
                if let Some(x) = p_val.last_mut() {
                    *x += v;
                }
                continue;
            }
            last = Some((r, c));
            p_row.push(r);
            p_val.push(v);
            p_colptr[c + 1] += 1;
        }
        for c in 0..n {
            p_colptr[c + 1] += p_colptr[c];
        }
        let pm = CscMatrix::new(n, n, p_colptr, p_row, p_val);
        // A: counting sort by column (stable: rows stay ascending).
        let nnz = self.a_val.len();
        let mut colptr = vec![0usize; n + 1];
        for &c in &self.a_col {
            colptr[c + 1] += 1;
        }
        for c in 0..n {
            colptr[c + 1] += colptr[c];
        }
        let mut next = colptr.clone();
        let mut rowval = vec![0usize; nnz];
        let mut nzval = vec![0.0; nnz];
        for k in 0..nnz {
            let c = self.a_col[k];
            let dst = next[c];
            next[c] += 1;
            rowval[dst] = self.a_row[k];
            nzval[dst] = self.a_val[k];
        }
        let pattern: Pattern = (
            n,
            self.n_eq,
            self.n_ineq,
            pm.colptr.clone(),
            pm.rowval.clone(),
            colptr.clone(),
            rowval.clone(),
        );
        let am = CscMatrix::new(m, n, colptr, rowval, nzval);
        let reuse = cache.pattern.as_ref() == Some(&pattern);
        let solver = match (reuse, cache.solver.as_mut()) {
            (true, Some(solver)) => {
                solver
                    .update_q(&self.q)
                    .and_then(|_| solver.update_A(&am))
                    .and_then(|_| solver.update_b(&self.b))
                    .map_err(|e| format!("update: {e:?}"))?;
                cache.reused += 1;
                solver
            }
            _ => {
                let mut cones = Vec::with_capacity(2);
                if self.n_eq > 0 {
                    cones.push(SupportedConeT::ZeroConeT(self.n_eq));
                }
                if self.n_ineq > 0 {
                    cones.push(SupportedConeT::NonnegativeConeT(self.n_ineq));
                }
                // 1e-7 relative/absolute gap and feasibility: far below what the SCO's own
                // acceptance tests resolve. Iterative refinement off: the KKT systems here
                // are well conditioned (box rows on every variable) and it costs ~40% of the
                // solve time. No presolve: it would forbid in-place data updates.
                let tol = 1e-7;
                let settings = DefaultSettingsBuilder::default()
                    .verbose(false)
                    .max_iter(100)
                    .tol_gap_abs(tol)
                    .tol_gap_rel(tol)
                    .tol_feas(tol)
                    .iterative_refinement_enable(false)
                    .presolve_enable(false)
                    .build()
                    .map_err(|e| format!("settings: {e:?}"))?;
                cache.pattern = None;
                cache.solver = None;
                let solver = DefaultSolver::new(&pm, &self.q, &am, &self.b, &cones, settings)
                    .map_err(|e| format!("setup: {e:?}"))?;
                cache.pattern = Some(pattern);
                cache.solver.insert(solver)
            }
        };
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver.solution.x.clone()),
            s => Err(format!("status {s:?}")),
        }
    }
}

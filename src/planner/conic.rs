//! A small builder for conic programs in Clarabel's standard form.
//!
//! Owns: variables, affine expressions, cone blocks and the assembly of
//! `min ½ xᵀPx + cᵀx + c₀  s.t.  A x + s = b, s ∈ K` into compressed sparse columns
//! (triplets sorted once, duplicates summed, no dense intermediates).
//! Must not: know about UAVs, call the solver (that is `solve.rs`), or read the clock.
//!
//! Every constraint is written as "an affine expression lies in a cone":
//! `e(x) = Σ aᵢ xᵢ + e₀ ∈ K` becomes the rows `A = −a`, `b = e₀`, because Clarabel's
//! slack is `s = b − A x`.

/// A variable of the program (its column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Var(pub usize);

/// An affine expression `Σ coef·x + constant`.
#[derive(Debug, Clone, Default)]
pub struct Expr {
    /// Linear terms; a variable may appear more than once (terms are summed).
    pub terms: Vec<(Var, f64)>,
    /// The constant part.
    pub constant: f64,
}

impl Expr {
    /// The constant expression `c`.
    pub fn constant(c: f64) -> Self {
        Expr {
            terms: Vec::new(),
            constant: c,
        }
    }

    /// The expression `coef · v`.
    pub fn term(v: Var, coef: f64) -> Self {
        Expr {
            terms: vec![(v, coef)],
            constant: 0.0,
        }
    }

    /// Adds `coef · v` (builder style).
    pub fn plus(mut self, v: Var, coef: f64) -> Self {
        self.terms.push((v, coef));
        self
    }

    /// The expression times `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        Expr {
            terms: self.terms.iter().map(|&(v, c)| (v, factor * c)).collect(),
            constant: factor * self.constant,
        }
    }

    /// Adds `factor · other` (builder style).
    pub fn add_scaled(mut self, other: &Expr, factor: f64) -> Self {
        self.terms
            .extend(other.terms.iter().map(|&(v, c)| (v, factor * c)));
        self.constant += factor * other.constant;
        self
    }

    /// Adds a constant (builder style).
    pub fn plus_const(mut self, c: f64) -> Self {
        self.constant += c;
        self
    }
}

/// The cones the planner uses, with Clarabel's conventions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cone {
    /// `e = 0`, one row per expression.
    Zero,
    /// `e ≥ 0`, one row per expression.
    Nonnegative,
    /// `(t, v…)` with `t ≥ ‖v‖₂`.
    SecondOrder,
    /// `(x, y, z)` with `y·exp(x/y) ≤ z`, `y > 0`.
    Exponential,
    /// `(x, y, z)` with `x^α y^(1−α) ≥ |z|`, `x, y ≥ 0`.
    Power(f64),
}

/// An assembled program: the data Clarabel takes, in CSC form.
#[derive(Debug, Clone)]
pub struct Assembled {
    /// Upper triangle of P: column pointers, row indices, values.
    pub p: Csc,
    /// Linear objective.
    pub c: Vec<f64>,
    /// Constant added to the objective.
    pub c0: f64,
    /// Constraint matrix A (rows × n).
    pub a: Csc,
    /// Right-hand side b.
    pub b: Vec<f64>,
    /// Cone blocks in row order: (cone, dimension).
    pub cones: Vec<(Cone, usize)>,
}

/// A matrix in compressed sparse column form.
#[derive(Debug, Clone)]
pub struct Csc {
    /// Rows.
    pub m: usize,
    /// Columns.
    pub n: usize,
    /// Column pointers (n + 1).
    pub colptr: Vec<usize>,
    /// Row index of each non-zero.
    pub rowval: Vec<usize>,
    /// Value of each non-zero.
    pub nzval: Vec<f64>,
}

impl Csc {
    /// Builds from triplets; sorts once by (column, row) and sums duplicates.
    fn from_triplets(m: usize, n: usize, mut t: Vec<(usize, usize, f64)>) -> Self {
        t.sort_unstable_by_key(|&(r, c, _)| (c, r));
        let mut colptr = vec![0usize; n + 1];
        let mut rowval = Vec::with_capacity(t.len());
        let mut nzval: Vec<f64> = Vec::with_capacity(t.len());
        let mut last: Option<(usize, usize)> = None;
        for (r, c, v) in t {
            if last == Some((r, c)) {
                if let Some(x) = nzval.last_mut() {
                    *x += v;
                }
                continue;
            }
            last = Some((r, c));
            rowval.push(r);
            nzval.push(v);
            colptr[c + 1] += 1;
        }
        for j in 0..n {
            colptr[j + 1] += colptr[j];
        }
        Csc {
            m,
            n,
            colptr,
            rowval,
            nzval,
        }
    }
}

/// Rows of one group of cones: triplets with group-local row numbers, and b.
#[derive(Debug, Default)]
struct Rows {
    a: Vec<(usize, usize, f64)>,
    b: Vec<f64>,
}

impl Rows {
    fn push(&mut self, exprs: &[Expr]) {
        for e in exprs {
            let row = self.b.len();
            for &(v, coef) in &e.terms {
                self.a.push((row, v.0, -coef));
            }
            self.b.push(e.constant);
        }
    }
}

/// Collects variables, objective and cone constraints.
///
/// Rows are grouped at assembly: all zero rows first, then all non-negative rows (one
/// cone each), then the other cones in the order they were added, so Clarabel sees a
/// handful of large linear cones instead of thousands of small ones.
#[derive(Debug, Default)]
pub struct Builder {
    n: usize,
    c: Vec<f64>,
    c0: f64,
    p: Vec<(usize, usize, f64)>,
    zero: Rows,
    nonneg: Rows,
    other: Rows,
    other_cones: Vec<(Cone, usize)>,
}

impl Builder {
    /// An empty program.
    pub fn new() -> Self {
        Self::default()
    }

    /// A new variable, unconstrained unless a cone says otherwise.
    pub fn var(&mut self) -> Var {
        self.n += 1;
        self.c.push(0.0);
        Var(self.n - 1)
    }

    /// `count` new variables.
    pub fn vars(&mut self, count: usize) -> Vec<Var> {
        (0..count).map(|_| self.var()).collect()
    }

    /// Adds `e` to the linear objective (its constant to c₀).
    pub fn minimize_linear(&mut self, e: &Expr) {
        for &(v, coef) in &e.terms {
            self.c[v.0] += coef;
        }
        self.c0 += e.constant;
    }

    /// Adds `weight · e²` to the objective.
    pub fn minimize_square(&mut self, weight: f64, e: &Expr) {
        // w (aᵀx + e₀)² = w xᵀ a aᵀ x + 2 w e₀ aᵀx + w e₀²; Clarabel's ½xᵀPx ⇒ P = 2 w a aᵀ.
        for (i, &(vi, ai)) in e.terms.iter().enumerate() {
            for (j, &(vj, aj)) in e.terms.iter().enumerate().skip(i) {
                let (r, c) = (vi.0.min(vj.0), vi.0.max(vj.0));
                // Pair (i, j) and its mirror (j, i) share one upper-triangle slot, except
                // when both are the same variable written twice: then both hit the diagonal.
                let mult = if i != j && vi == vj { 2.0 } else { 1.0 };
                self.p.push((r, c, mult * 2.0 * weight * ai * aj));
            }
            self.c[vi.0] += 2.0 * weight * e.constant * ai;
        }
        self.c0 += weight * e.constant * e.constant;
    }

    /// Constrains the expressions, in order, to lie in one cone.
    pub fn constrain(&mut self, cone: Cone, exprs: &[Expr]) {
        match cone {
            Cone::Zero => self.zero.push(exprs),
            Cone::Nonnegative => self.nonneg.push(exprs),
            Cone::SecondOrder | Cone::Exponential | Cone::Power(_) => {
                self.other.push(exprs);
                self.other_cones.push((cone, exprs.len()));
            }
        }
    }

    /// `e = 0`.
    pub fn equal_zero(&mut self, e: Expr) {
        self.constrain(Cone::Zero, &[e]);
    }

    /// `e ≥ 0`.
    pub fn nonneg(&mut self, e: Expr) {
        self.constrain(Cone::Nonnegative, &[e]);
    }

    /// Assembles the CSC data.
    pub fn assemble(self) -> Assembled {
        let (mz, mn) = (self.zero.b.len(), self.nonneg.b.len());
        let m = mz + mn + self.other.b.len();
        let mut cones = Vec::with_capacity(self.other_cones.len() + 2);
        if mz > 0 {
            cones.push((Cone::Zero, mz));
        }
        if mn > 0 {
            cones.push((Cone::Nonnegative, mn));
        }
        cones.extend(self.other_cones);
        let mut a = self.zero.a;
        a.extend(self.nonneg.a.into_iter().map(|(r, c, v)| (r + mz, c, v)));
        a.extend(
            self.other
                .a
                .into_iter()
                .map(|(r, c, v)| (r + mz + mn, c, v)),
        );
        let mut b = self.zero.b;
        b.extend(self.nonneg.b);
        b.extend(self.other.b);
        Assembled {
            p: Csc::from_triplets(self.n, self.n, self.p),
            c: self.c,
            c0: self.c0,
            a: Csc::from_triplets(m, self.n, a),
            b,
            cones,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assembly_groups_cones_and_sums_duplicates() {
        let mut b = Builder::new();
        let (x, y) = (b.var(), b.var());
        b.constrain(
            Cone::SecondOrder,
            &[Expr::constant(1.0), Expr::term(x, 1.0), Expr::term(y, 1.0)],
        );
        b.nonneg(Expr::term(x, 1.0).plus(x, 2.0).plus_const(4.0));
        b.equal_zero(Expr::term(y, 1.0).plus_const(-1.0));
        b.nonneg(Expr::term(y, 1.0));
        let a = b.assemble();
        assert_eq!(
            a.cones,
            vec![
                (Cone::Zero, 1),
                (Cone::Nonnegative, 2),
                (Cone::SecondOrder, 3)
            ]
        );
        // Rows: zero (y), nonneg (3x + 4, y), SOC (1, x, y); A = −coefficients.
        assert_eq!(a.b, vec![-1.0, 4.0, 0.0, 1.0, 0.0, 0.0]);
        assert_eq!(a.a.colptr, vec![0, 2, 5]);
        assert_eq!(a.a.rowval, vec![1, 4, 0, 2, 5]);
        assert_eq!(a.a.nzval, vec![-3.0, -1.0, -1.0, -1.0, -1.0]);
    }

    #[test]
    fn squares_land_in_the_upper_triangle() {
        // 3 (x − 2y + 1)² = 3x² − 12xy + 12y² + 6x − 12y + 3, so P = [[6, −12], [−12, 24]].
        let mut b = Builder::new();
        let (x, y) = (b.var(), b.var());
        b.minimize_square(3.0, &Expr::term(x, 1.0).plus(y, -2.0).plus_const(1.0));
        let a = b.assemble();
        assert_eq!(a.p.colptr, vec![0, 1, 3]);
        assert_eq!(a.p.rowval, vec![0, 0, 1]);
        assert_eq!(a.p.nzval, vec![6.0, -12.0, 24.0]);
        assert_eq!(a.c, vec![6.0, -12.0]);
        assert_eq!(a.c0, 3.0);
    }
}

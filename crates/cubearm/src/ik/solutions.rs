//! A list of IK solutions of one arm: rows of `dof` joint values in one flat buffer.

/// IK solutions, each `dof` joint values (rad or m), stored row after row in one buffer: no
/// allocation per solution, and a call that reuses the list allocates nothing once it has grown
/// to the arm's usual count.
///
/// # Example
/// ```
/// use cubearm::ik::IkSolutions;
/// let mut s = IkSolutions::new(2);
/// s.push(&[0.1, 0.2]);
/// s.push(&[0.3, 0.4]);
/// assert_eq!(s.len(), 2);
/// assert_eq!(s.get(1), &[0.3, 0.4]);
/// assert_eq!(s.iter().map(|q| q[0]).sum::<f64>(), 0.4);
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IkSolutions {
    dof: usize,
    /// Number of solutions (kept, not divided out: `len` is read in the filter's loops).
    len: usize,
    q: Vec<f64>,
}

impl IkSolutions {
    /// An empty list for an arm of `dof` joints.
    pub fn new(dof: usize) -> Self {
        Self::with_capacity(dof, 0)
    }

    /// An empty list with room for `n` solutions.
    pub fn with_capacity(dof: usize, n: usize) -> Self {
        IkSolutions {
            dof,
            len: 0,
            q: Vec::with_capacity(n * dof),
        }
    }

    /// Joints per solution.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of solutions.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there is no solution.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Solution `i`.
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn get(&self, i: usize) -> &[f64] {
        &self.q[i * self.dof..(i + 1) * self.dof]
    }

    /// The solutions in order.
    pub fn iter(&self) -> std::slice::ChunksExact<'_, f64> {
        self.q.chunks_exact(self.dof.max(1))
    }

    /// Every solution's values, row after row (`len() * dof()` numbers).
    pub fn as_flat(&self) -> &[f64] {
        &self.q
    }

    /// Removes every solution and sets the joint count (keeps the buffer).
    pub fn reset(&mut self, dof: usize) {
        self.dof = dof;
        self.clear();
    }

    /// Removes every solution (keeps the buffer and the joint count).
    pub fn clear(&mut self) {
        self.q.clear();
        self.len = 0;
    }

    /// Appends a solution.
    ///
    /// # Panics
    /// If `q.len() != dof()`.
    pub fn push(&mut self, q: &[f64]) {
        crate::model::check_len("IkSolutions::push: q", self.dof, q.len());
        self.q.extend_from_slice(q);
        self.len += 1;
    }

    /// Appends a solution of a known joint count (the filter's: a fixed-size copy instead of a
    /// call to memcpy).
    #[inline]
    pub(crate) fn push_fixed<const N: usize>(&mut self, q: &[f64; N]) {
        debug_assert_eq!(N, self.dof);
        self.q.extend_from_slice(q);
        self.len += 1;
    }

    /// Removes solution `i`, moving the last one into its place.
    pub fn swap_remove(&mut self, i: usize) {
        let n = self.len();
        assert!(i < n, "swap_remove: index {i} of {n} solutions");
        let d = self.dof;
        if i + 1 < n {
            let (head, tail) = self.q.split_at_mut((n - 1) * d);
            head[i * d..(i + 1) * d].copy_from_slice(tail);
        }
        self.q.truncate((n - 1) * d);
        self.len -= 1;
    }
}

impl IkSolutions {
    /// Orders the solutions by `sum_j (q_j - q_ref_j)^2`, nearest first (insertion sort: a few
    /// dozen rows at most, and no allocation).
    ///
    /// # Panics
    /// If `q_ref` is shorter than `dof()`.
    pub fn sort_by_distance(&mut self, q_ref: &[f64]) {
        let d = self.dof;
        let dist = |q: &[f64]| (0..d).map(|j| (q[j] - q_ref[j]).powi(2)).sum::<f64>();
        for i in 1..self.len {
            let mut k = i;
            while k > 0 && dist(self.get(k)) < dist(self.get(k - 1)) {
                let (head, tail) = self.q.split_at_mut(k * d);
                head[(k - 1) * d..].swap_with_slice(&mut tail[..d]);
                k -= 1;
            }
        }
    }
}

impl<'a> IntoIterator for &'a IkSolutions {
    type Item = &'a [f64];
    type IntoIter = std::slice::ChunksExact<'a, f64>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swap_remove_keeps_the_others() {
        let mut s = IkSolutions::new(3);
        for k in 0..4 {
            let v = k as f64;
            s.push(&[v, v + 0.1, v + 0.2]);
        }
        s.swap_remove(1);
        assert_eq!(s.len(), 3);
        assert_eq!(s.get(1), &[3.0, 3.1, 3.2]);
        s.swap_remove(2);
        assert_eq!(s.as_flat(), &[0.0, 0.1, 0.2, 3.0, 3.1, 3.2]);
    }

    #[test]
    fn sort_by_distance_puts_the_nearest_first() {
        let mut s = IkSolutions::new(2);
        for v in [[3.0, 0.0], [-1.0, 0.5], [0.2, 0.1], [2.0, -2.0]] {
            s.push(&v);
        }
        s.sort_by_distance(&[0.0, 0.0]);
        assert_eq!(s.as_flat(), &[0.2, 0.1, -1.0, 0.5, 2.0, -2.0, 3.0, 0.0]);
    }
}

//! Tabulated distributions sampled by inverting their CDF (pbrt-v4 section A.4): a
//! piecewise-constant one (discrete for light selection, continuous for the rows and
//! columns of `piecewise2d`), and an O(1) inverse-CDF table for wavelengths and pixel
//! filters.

/// A discrete / piecewise-constant distribution over n bins on [0, 1).
#[derive(Clone, Debug, Default)]
pub struct Distribution1D {
    func: Vec<f32>,
    cdf: Vec<f32>,
    integral: f32,
}

impl Distribution1D {
    /// From non-negative weights; all-zero weights give the uniform distribution.
    pub fn new(weights: &[f32]) -> Self {
        let n = weights.len().max(1);
        let mut func: Vec<f32> = weights.iter().map(|w| w.abs()).collect();
        if func.is_empty() {
            func.push(1.0);
        }
        let mut cdf = vec![0.0f32; n + 1];
        let mut acc = 0.0f64;
        for i in 0..n {
            acc += func[i] as f64 / n as f64;
            cdf[i + 1] = acc as f32;
        }
        let integral = acc as f32;
        if integral == 0.0 {
            for (i, c) in cdf.iter_mut().enumerate() {
                *c = i as f32 / n as f32;
            }
        } else {
            for c in cdf.iter_mut() {
                *c /= integral;
            }
        }
        Self {
            func,
            cdf,
            integral,
        }
    }

    pub fn len(&self) -> usize {
        self.func.len()
    }
    pub fn is_empty(&self) -> bool {
        self.func.is_empty()
    }
    pub fn integral(&self) -> f32 {
        self.integral
    }

    /// A bin index with probability proportional to its weight; returns (index, pmf,
    /// u remapped to [0,1) within the bin).
    #[inline]
    pub fn sample_discrete(&self, u: f32) -> (usize, f32, f32) {
        let i = self.find(u);
        let width = self.cdf[i + 1] - self.cdf[i];
        let u_remapped = if width > 0.0 {
            ((u - self.cdf[i]) / width).min(1.0 - f32::EPSILON)
        } else {
            0.0
        };
        (i, self.pmf(i), u_remapped)
    }

    /// Probability of bin `i` under `sample_discrete`.
    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        if self.integral == 0.0 {
            return 1.0 / self.func.len() as f32;
        }
        self.func[i] / (self.integral * self.func.len() as f32)
    }

    /// A point of [0, 1) drawn from the piecewise-constant density, its density, and its
    /// bin (pbrt-v4's `PiecewiseConstant1D::Sample`).
    #[inline]
    pub fn sample_continuous(&self, u: f32) -> (f32, f32, usize) {
        let (i, _, du) = self.sample_discrete(u);
        let x = ((i as f32 + du) / self.func.len() as f32).min(1.0 - f32::EPSILON / 2.0);
        (x, self.density(i), i)
    }

    /// The density of bin `i` under `sample_continuous`: 0 for an all-zero function, which
    /// `sample_continuous` still samples uniformly (as pbrt-v4).
    #[inline]
    pub fn density(&self, i: usize) -> f32 {
        if self.integral > 0.0 {
            self.func[i] / self.integral
        } else {
            0.0
        }
    }

    /// The bin `sample_discrete` picks for `u`, without its pmf and remapped `u`: a
    /// value in `0..len()`.
    #[inline]
    pub fn find(&self, u: f32) -> usize {
        // Largest i with cdf[i] <= u, skipping zero-width bins.
        let i = self.cdf.partition_point(|&c| c <= u);
        i.saturating_sub(1).min(self.func.len() - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discrete_pmf_matches_weights() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0]);
        assert!(
            (d.pmf(0) - 0.25).abs() < 1e-6 && d.pmf(1) == 0.0 && (d.pmf(2) - 0.75).abs() < 1e-6
        );
        assert_eq!(d.sample_discrete(0.1).0, 0);
        assert_eq!(d.sample_discrete(0.3).0, 2);
        assert_eq!(d.sample_discrete(0.999).0, 2);
    }

    #[test]
    fn continuous_sampling_inverts_the_cdf() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0]);
        assert!((d.integral() - 4.0 / 3.0).abs() < 1e-6);
        let (x, pdf, o) = d.sample_continuous(0.125);
        assert!((x - 1.0 / 6.0).abs() < 1e-6 && o == 0 && (pdf - 0.75).abs() < 1e-6);
        // u = 0.25 is the start of bin 2: the empty bin 1 is skipped.
        let (x, pdf, o) = d.sample_continuous(0.25);
        assert!((x - 2.0 / 3.0).abs() < 1e-6 && o == 2 && (pdf - 2.25).abs() < 1e-6);
        let zero = Distribution1D::new(&[0.0, 0.0]);
        assert_eq!(zero.sample_continuous(0.7).1, 0.0);
    }
}

/// A 1D distribution sampled in O(1) through a tabulated inverse CDF: `x[k]` is the
/// exact quantile at u = k / n and samples interpolate linearly between quantiles. The
/// density of that map is piecewise constant, 1 / (n (x[k+1] - x[k])) on segment k, and
/// `sample` returns exactly it, so estimators stay unbiased; it differs from the target
/// density by O(1/n^2).
#[derive(Clone, Debug)]
pub struct InverseCdfTable {
    x: Box<[f32]>,
    /// Density on each segment, precomputed so sampling divides nothing.
    pdf: Box<[f32]>,
}

impl InverseCdfTable {
    /// From the exact quantile function `q(u)`, u in [0, 1], with `n` segments.
    pub fn from_quantile(q: impl Fn(f64) -> f64, n: usize) -> Self {
        let n = n.max(1);
        let x: Box<[f32]> = (0..=n).map(|k| q(k as f64 / n as f64) as f32).collect();
        let pdf = x
            .windows(2)
            .map(|w| {
                if w[1] > w[0] {
                    1.0 / (n as f32 * (w[1] - w[0]))
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        Self { x, pdf }
    }

    /// From a non-negative density on [a, b] (need not be normalised), integrated
    /// numerically on a fine grid and inverted.
    pub fn from_density(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> Self {
        let fine = 16 * n.max(1);
        let h = (b - a) / fine as f64;
        let mut cdf = Vec::with_capacity(fine + 1);
        cdf.push(0.0f64);
        for i in 0..fine {
            let v = f(a + (i as f64 + 0.5) * h).abs();
            cdf.push(cdf[i] + v * h);
        }
        let total = cdf[fine];
        if total <= 0.0 {
            return Self::from_quantile(|u| a + u * (b - a), n);
        }
        Self::from_quantile(
            |u| {
                let target = u * total;
                let j = cdf
                    .partition_point(|&c| c < target)
                    .saturating_sub(1)
                    .min(fine - 1);
                let seg = cdf[j + 1] - cdf[j];
                let t = if seg > 0.0 {
                    ((target - cdf[j]) / seg).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                a + (j as f64 + t) * h
            },
            n,
        )
    }

    /// A sample and its density.
    #[inline]
    pub fn sample(&self, u: f32) -> (f32, f32) {
        let (x, k) = self.sample_segment(u);
        (x, self.pdf[k])
    }

    /// The sample of `sample` without its density.
    #[inline]
    pub fn sample_point(&self, u: f32) -> f32 {
        self.sample_segment(u).0
    }

    #[inline(always)]
    fn sample_segment(&self, u: f32) -> (f32, usize) {
        let n = self.x.len() - 1;
        let t = u * n as f32;
        let k = (t as u32 as usize).min(n - 1);
        let (x0, x1) = (self.x[k], self.x[k + 1]);
        (x0 + (t - k as f32) * (x1 - x0), k)
    }
}

#[cfg(test)]
mod inverse_cdf_tests {
    use super::*;

    #[test]
    fn quantiles_of_a_linear_density() {
        // f(x) = 2x on [0, 1]: quantile sqrt(u), density 2x.
        let t = InverseCdfTable::from_density(|x| 2.0 * x, 0.0, 1.0, 256);
        for &u in &[0.1f32, 0.25, 0.5, 0.9] {
            let (x, pdf) = t.sample(u);
            assert!((x - u.sqrt()).abs() < 1e-3, "{u} {x}");
            assert!((pdf - 2.0 * x).abs() < 2e-2, "{x} {pdf}");
        }
    }

    #[test]
    fn returned_density_is_that_of_the_map() {
        // Integrating 1/pdf over u gives the length of the domain exactly.
        let t = InverseCdfTable::from_quantile(|u| u * u * 3.0, 100);
        let n = 100_000;
        let len: f64 = (0..n)
            .map(|i| 1.0 / t.sample((i as f32 + 0.5) / n as f32).1 as f64 / n as f64)
            .sum();
        assert!((len - 3.0).abs() < 1e-3, "{len}");
    }
}

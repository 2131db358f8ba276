//! Pixel reconstruction filters (pbrt-v4 section 8.8) and their importance sampling by a
//! tabulated distribution (pbrt-v4 `FilterSampler`): each camera sample lands at an
//! offset drawn from |f| and carries the weight f / pdf, so no sample is shared between
//! pixels and the image is independent of the order of work.

use crate::sampling::InverseCdfTable;
use glam::Vec2;

/// A separable or radial filter with its half-width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    Box { radius: Vec2 },
    Triangle { radius: Vec2 },
    Gaussian { radius: Vec2, sigma: f32 },
    Mitchell { radius: Vec2, b: f32, c: f32 },
    LanczosSinc { radius: Vec2, tau: f32 },
}

impl Filter {
    pub fn radius(&self) -> Vec2 {
        match *self {
            Filter::Box { radius }
            | Filter::Triangle { radius }
            | Filter::Gaussian { radius, .. }
            | Filter::Mitchell { radius, .. }
            | Filter::LanczosSinc { radius, .. } => radius,
        }
    }

    /// The filter's factor along one axis (0 = x, 1 = y): eval(p) = eval_axis(0, p.x) *
    /// eval_axis(1, p.y) for every filter here.
    pub fn eval_axis(&self, axis: usize, x: f32) -> f32 {
        let r = self.radius()[axis];
        match *self {
            Filter::Box { .. } => {
                if x.abs() <= r {
                    1.0
                } else {
                    0.0
                }
            }
            Filter::Triangle { .. } => (r - x.abs()).max(0.0),
            Filter::Gaussian { sigma, .. } => (gaussian(x, sigma) - gaussian(r, sigma)).max(0.0),
            Filter::Mitchell { b, c, .. } => mitchell_1d(2.0 * x / r, b, c),
            Filter::LanczosSinc { tau, .. } => windowed_sinc(x, r, tau),
        }
    }

    /// The filter's (signed) integral over its support, pbrt-v4's `Filter::Integral`
    /// (midpoint rule, 4096 steps per axis: the filters are separable).
    pub fn integral(&self) -> f32 {
        let r = self.radius();
        let axis = |a: usize| {
            let n = 4096;
            let h = 2.0 * r[a] as f64 / n as f64;
            (0..n)
                .map(|i| self.eval_axis(a, (-r[a] as f64 + (i as f64 + 0.5) * h) as f32) as f64 * h)
                .sum::<f64>()
        };
        (axis(0) * axis(1)) as f32
    }

    pub fn eval(&self, p: Vec2) -> f32 {
        match *self {
            Filter::Box { radius } => {
                if p.x.abs() <= radius.x && p.y.abs() <= radius.y {
                    1.0
                } else {
                    0.0
                }
            }
            Filter::Triangle { radius } => {
                (radius.x - p.x.abs()).max(0.0) * (radius.y - p.y.abs()).max(0.0)
            }
            Filter::Gaussian { radius, sigma } => {
                let g = |x: f32, r: f32| (gaussian(x, sigma) - gaussian(r, sigma)).max(0.0);
                g(p.x, radius.x) * g(p.y, radius.y)
            }
            Filter::Mitchell { radius, b, c } => {
                mitchell_1d(2.0 * p.x / radius.x, b, c) * mitchell_1d(2.0 * p.y / radius.y, b, c)
            }
            Filter::LanczosSinc { radius, tau } => {
                windowed_sinc(p.x, radius.x, tau) * windowed_sinc(p.y, radius.y, tau)
            }
        }
    }
}

fn gaussian(x: f32, sigma: f32) -> f32 {
    (1.0 / (2.0 * std::f32::consts::PI * sigma * sigma).sqrt())
        * (-x * x / (2.0 * sigma * sigma)).exp()
}

fn mitchell_1d(x: f32, b: f32, c: f32) -> f32 {
    let x = x.abs();
    if x <= 1.0 {
        ((12.0 - 9.0 * b - 6.0 * c) * x * x * x
            + (-18.0 + 12.0 * b + 6.0 * c) * x * x
            + (6.0 - 2.0 * b))
            / 6.0
    } else if x <= 2.0 {
        ((-b - 6.0 * c) * x * x * x
            + (6.0 * b + 30.0 * c) * x * x
            + (-12.0 * b - 48.0 * c) * x
            + (8.0 * b + 24.0 * c))
            / 6.0
    } else {
        0.0
    }
}

fn sinc(x: f32) -> f32 {
    if x.abs() < 1e-5 {
        1.0
    } else {
        let px = std::f32::consts::PI * x;
        px.sin() / px
    }
}

fn windowed_sinc(x: f32, radius: f32, tau: f32) -> f32 {
    if x.abs() > radius {
        0.0
    } else {
        sinc(x) * sinc(x / tau)
    }
}

/// Equal-probability segments of each axis's table. Each holds exactly 1/N of |f|'s mass
/// (its ends are exact quantiles), so the sampled offsets give any interval its true mass
/// to within 2/N; only inside a segment is the density flattened, which matters in the
/// tails, where one segment spans a wide stretch of low density. N is also few enough to
/// stay in the L1 cache: a positive filter's sampling reads only the quantiles (8 KiB),
/// and both axes share them where they can. With 8192 segments, the two tables of
/// quantiles and densities (128 KiB) missed the L1 cache often enough to cost 3-4 % of a
/// cornell render (`perf annotate` of the pixel loop).
const FILTER_TABLE_SEGMENTS: usize = 2048;

/// Draws filter offsets by importance. Every pbrt-v4 filter is a product f(x) g(y), so
/// each axis is sampled from its own |factor| through an O(1) inverse-CDF table.
#[derive(Clone, Debug)]
pub struct FilterSampler {
    filter: Filter,
    /// The x axis's table and the y axis's, `None` where it would be the same (equal
    /// radii): one table stays in the L1 cache next to the path's data.
    tables: Option<(InverseCdfTable, Option<InverseCdfTable>)>,
    /// Integral of |f| over the filter's support.
    integral: f32,
    /// The filter has no negative lobes, so every sample's weight is `integral`.
    positive: bool,
}

impl FilterSampler {
    pub fn new(filter: Filter) -> Self {
        let r = filter.radius();
        let integral_axis = |axis: usize| {
            let n = 4096;
            let h = 2.0 * r[axis] / n as f32;
            (0..n)
                .map(|i| {
                    filter
                        .eval_axis(axis, -r[axis] + (i as f32 + 0.5) * h)
                        .abs()
                        * h
                })
                .sum::<f32>()
        };
        let integral = integral_axis(0) * integral_axis(1);
        if let Filter::Box { .. } = filter {
            return Self {
                filter,
                tables: None,
                integral,
                positive: true,
            };
        }
        let positive = matches!(filter, Filter::Gaussian { .. } | Filter::Triangle { .. });
        let table = |axis: usize, radius: f32| {
            InverseCdfTable::from_density(
                |x| filter.eval_axis(axis, x as f32) as f64,
                -radius as f64,
                radius as f64,
                FILTER_TABLE_SEGMENTS,
            )
        };
        // A filter's factors differ between the axes only by their radius.
        let y = (r.y != r.x).then(|| table(1, r.y));
        Self {
            filter,
            tables: Some((table(0, r.x), y)),
            integral,
            positive,
        }
    }

    /// An offset from the pixel centre and the sample's weight f / pdf.
    #[inline]
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        match &self.tables {
            None => {
                let r = self.filter.radius();
                (
                    Vec2::new((2.0 * u.x - 1.0) * r.x, (2.0 * u.y - 1.0) * r.y),
                    self.integral,
                )
            }
            Some((tx, ty)) => {
                let ty = ty.as_ref().unwrap_or(tx);
                // The density follows |f| (to the table's resolution), so f / pdf is the
                // integral of |f| times f's sign: no exp() per sample for positive filters,
                // and no density to look up.
                if self.positive {
                    return (
                        Vec2::new(tx.sample_point(u.x), ty.sample_point(u.y)),
                        self.integral,
                    );
                }
                let (x, px) = tx.sample(u.x);
                let (y, py) = ty.sample(u.y);
                let p = Vec2::new(x, y);
                let pdf = px * py;
                (
                    p,
                    if pdf.is_finite() && pdf > 0.0 {
                        self.filter.eval(p) / pdf
                    } else {
                        0.0
                    },
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_offsets_follow_the_filter() {
        let fs = FilterSampler::new(Filter::Gaussian {
            radius: Vec2::splat(1.5),
            sigma: 0.5,
        });
        let mut sum2 = 0.0;
        let mut wsum = 0.0f32;
        let n = 64;
        for i in 0..n {
            for j in 0..n {
                let (p, w) = fs.sample(Vec2::new(
                    (i as f32 + 0.5) / n as f32,
                    (j as f32 + 0.5) / n as f32,
                ));
                assert!(w > 0.0);
                wsum += w;
                assert!(p.x.abs() <= 1.5 && p.y.abs() <= 1.5);
                sum2 += p.x * p.x;
            }
        }
        // Variance of the truncated, shifted gaussian is a little under sigma^2 = 0.25.
        let var = sum2 / (n * n) as f32;
        assert!(var > 0.18 && var < 0.25, "{var}");
        assert!(wsum > 0.0);
    }

    /// Checks that the offsets `fs` draws along `axis` follow the filter's factor there: a
    /// histogram of 200,000 samples in 30 bins matches f_axis / integral(f_axis), each bin
    /// within 4 binomial standard errors (sqrt(p (1 - p) / n)) plus the table's own bound:
    /// its segments hold exactly 1/N of the mass each, so an interval's sampled mass is off
    /// only in the two segments it cuts, by at most 2/N.
    fn assert_axis_follows_the_filter(f: Filter, axis: usize, seed: u64) {
        let fs = FilterSampler::new(f);
        let r = f.radius()[axis];
        let mut rng = crate::sampling::rng::SplitMix64::new(seed);
        let (n, bins) = (200_000usize, 30usize);
        let mut hist = vec![0usize; bins];
        for _ in 0..n {
            let (a, b) = rng.uniform2();
            let (p, _) = fs.sample(Vec2::new(a, b));
            let v = [p.x, p.y][axis];
            assert!(v.abs() <= r, "{v} beyond the radius {r}");
            hist[(((v + r) / (2.0 * r) * bins as f32) as usize).min(bins - 1)] += 1;
        }
        let m = 100 * bins;
        let fa: Vec<f64> = (0..m)
            .map(|i| f.eval_axis(axis, -r + 2.0 * r * (i as f32 + 0.5) / m as f32) as f64)
            .collect();
        let total: f64 = fa.iter().sum();
        for k in 0..bins {
            let p: f64 = fa[k * 100..(k + 1) * 100].iter().sum::<f64>() / total;
            let got = hist[k] as f64 / n as f64;
            let se = (p * (1.0 - p) / n as f64).sqrt();
            let table = 2.0 / FILTER_TABLE_SEGMENTS as f64;
            assert!(
                (got - p).abs() < 4.0 * se + table,
                "axis {axis} bin {k}: {got} vs {p}"
            );
        }
    }

    /// A Gaussian's offsets follow its factor along both axes.
    #[test]
    fn sampled_offsets_follow_the_filter_shape() {
        let f = Filter::Gaussian {
            radius: Vec2::splat(1.5),
            sigma: 0.5,
        };
        assert_axis_follows_the_filter(f, 0, 11);
        assert_axis_follows_the_filter(f, 1, 12);
    }

    /// Equal radii share one table; unequal radii keep one each, and each axis follows
    /// its own factor.
    #[test]
    fn axes_share_a_table_only_when_they_are_alike() {
        let alike = FilterSampler::new(Filter::Gaussian {
            radius: Vec2::splat(1.5),
            sigma: 0.5,
        });
        assert!(matches!(alike.tables, Some((_, None))));
        let wide_y = Filter::Gaussian {
            radius: Vec2::new(1.5, 2.5),
            sigma: 0.5,
        };
        assert!(matches!(
            FilterSampler::new(wide_y).tables,
            Some((_, Some(_)))
        ));
        assert_axis_follows_the_filter(wide_y, 0, 13);
        assert_axis_follows_the_filter(wide_y, 1, 14);
    }

    /// Mitchell's negative lobes: E[f / pdf] is still the signed integral.
    #[test]
    fn mitchell_weights_carry_the_sign() {
        let f = Filter::Mitchell {
            radius: Vec2::splat(2.0),
            b: 1.0 / 3.0,
            c: 1.0 / 3.0,
        };
        let fs = FilterSampler::new(f);
        let n = 256;
        let (mut wsum, mut neg) = (0.0f64, 0);
        for i in 0..n {
            for j in 0..n {
                let (_, w) = fs.sample(Vec2::new(
                    (i as f32 + 0.5) / n as f32,
                    (j as f32 + 0.5) / n as f32,
                ));
                wsum += w as f64;
                neg += (w < 0.0) as i32;
            }
        }
        let m = 2000;
        let one: f64 = (0..m)
            .map(|i| {
                f.eval_axis(0, -2.0 + 4.0 * (i as f32 + 0.5) / m as f32) as f64 * 4.0 / m as f64
            })
            .sum();
        assert!(neg > 0);
        assert!(
            (wsum / (n * n) as f64 / (one * one) - 1.0).abs() < 1e-2,
            "{} {}",
            wsum / (n * n) as f64,
            one * one
        );
    }
}

//! Statistical estimates: means with standard errors from independent replicas, from
//! Flyvbjerg–Petersen blocking of correlated series, and from the jackknife for ratios of
//! averages.
//!
//! Blocking follows Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989): pairwise averaging of
//! a series halves its length and, once blocks are longer than the correlation time, the naive
//! standard error of the block means stops growing. The block level is chosen by the
//! criterion B³ > 2N (σ_B/σ_1)⁴ of Lee, Ng, Needs (Phys. Rev. B 83, 2011), which balances the
//! bias of short blocks against the noise of few blocks.

/// A statistical estimate: a mean and its standard error.
///
/// Theory results carry `std_error = 0`. When fewer than two independent samples exist the
/// error is unknown and `std_error` is infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The estimated value.
    pub mean: f64,
    /// Standard error of `mean`.
    pub std_error: f64,
    /// Number of independent samples (replicas or blocks) behind the error; 0 for exact
    /// values.
    pub samples: usize,
}

impl Estimate {
    /// An exact value (theory): zero error.
    pub fn exact(value: f64) -> Self {
        Self {
            mean: value,
            std_error: 0.0,
            samples: 0,
        }
    }

    /// Mean and standard error s/√M of independent samples.
    pub fn from_independent(values: &[f64]) -> Self {
        let m = values.len();
        if m == 0 {
            return Self {
                mean: f64::NAN,
                std_error: f64::INFINITY,
                samples: 0,
            };
        }
        let mean = values.iter().sum::<f64>() / m as f64;
        let std_error = if m < 2 {
            f64::INFINITY
        } else {
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (m - 1) as f64;
            (var / m as f64).sqrt()
        };
        Self {
            mean,
            std_error,
            samples: m,
        }
    }

    /// Combines the estimates of independent replicas of the same quantity: the mean of the
    /// means, with the error from their scatter.
    pub fn from_replicas(replicas: &[Estimate]) -> Self {
        let means: Vec<f64> = replicas.iter().map(|e| e.mean).collect();
        Self::from_independent(&means)
    }

    /// True when the estimate is within `k` combined standard errors of `other`.
    pub fn agrees_with(&self, other: &Estimate, k: f64) -> bool {
        let se = (self.std_error.powi(2) + other.std_error.powi(2)).sqrt();
        (self.mean - other.mean).abs() <= k * se
    }

    /// Relative standard error |std_error/mean|.
    pub fn relative_error(&self) -> f64 {
        (self.std_error / self.mean).abs()
    }
}

impl core::fmt::Display for Estimate {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if self.std_error == 0.0 {
            write!(f, "{:.6}", self.mean)
        } else if self.std_error.is_finite() {
            write!(f, "{:.6} ± {:.2e}", self.mean, self.std_error)
        } else {
            write!(f, "{:.6} ± ?", self.mean)
        }
    }
}

/// One level of a blocking analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockLevel {
    /// Samples per block.
    pub block_size: usize,
    /// Number of blocks.
    pub blocks: usize,
    /// Naive standard error of the mean from the block means.
    pub std_error: f64,
    /// Uncertainty of `std_error` itself, std_error/√(2(blocks − 1)).
    pub std_error_uncertainty: f64,
}

/// Streaming Flyvbjerg–Petersen blocking of a correlated scalar series, in O(log N) memory.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BlockAverager {
    count: u64,
    total: f64,
    /// Per level: (sum of block means, sum of squared block means, blocks, pending half-block).
    levels: Vec<(f64, f64, u64, Option<f64>)>,
}

impl BlockAverager {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends one value of the series.
    pub fn push(&mut self, value: f64) {
        self.count += 1;
        self.total += value;
        let mut carry = value;
        let mut level = 0;
        loop {
            if level == self.levels.len() {
                self.levels.push((0.0, 0.0, 0, None));
            }
            let entry = &mut self.levels[level];
            entry.0 += carry;
            entry.1 += carry * carry;
            entry.2 += 1;
            match entry.3.take() {
                None => {
                    entry.3 = Some(carry);
                    break;
                }
                Some(previous) => {
                    carry = 0.5 * (previous + carry);
                    level += 1;
                }
            }
        }
    }

    /// Number of values pushed.
    pub fn len(&self) -> u64 {
        self.count
    }

    /// True when nothing was pushed.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Mean of the whole series.
    pub fn mean(&self) -> f64 {
        self.total / self.count as f64
    }

    /// The blocking levels with at least two blocks.
    pub fn levels(&self) -> Vec<BlockLevel> {
        self.levels
            .iter()
            .enumerate()
            .filter(|(_, l)| l.2 >= 2)
            .map(|(k, &(sum, sum_sq, blocks, _))| {
                let b = blocks as f64;
                let mean = sum / b;
                let var = ((sum_sq / b) - mean * mean).max(0.0) * b / (b - 1.0);
                let std_error = (var / b).sqrt();
                BlockLevel {
                    block_size: 1 << k,
                    blocks: blocks as usize,
                    std_error,
                    std_error_uncertainty: std_error / (2.0 * (b - 1.0)).sqrt(),
                }
            })
            .collect()
    }

    /// The level chosen by the Lee–Ng–Needs criterion B³ > 2N (σ_B/σ_1)⁴, or `None` when the
    /// series is too short for any level to satisfy it with at least 4 blocks.
    pub fn optimal_level(&self) -> Option<BlockLevel> {
        let levels = self.levels();
        let first = levels.first()?.std_error;
        let n = self.count as f64;
        levels.into_iter().find(|l| {
            let b = l.block_size as f64;
            let ratio = if first > 0.0 {
                l.std_error / first
            } else {
                1.0
            };
            b.powi(3) > 2.0 * n * ratio.powi(4) && l.blocks >= 4
        })
    }

    /// Mean of the series with the blocking standard error. When no level satisfies the
    /// criterion the series is too short for its correlation time: the error is then that of
    /// the coarsest level with at least 4 blocks, a lower bound, and `samples` says how many
    /// blocks it rests on.
    pub fn estimate(&self) -> Estimate {
        let chosen = self
            .optimal_level()
            .or_else(|| self.levels().into_iter().rev().find(|l| l.blocks >= 4));
        match chosen {
            Some(level) => Estimate {
                mean: self.mean(),
                std_error: level.std_error,
                samples: level.blocks,
            },
            None => Estimate {
                mean: if self.count > 0 {
                    self.mean()
                } else {
                    f64::NAN
                },
                std_error: f64::INFINITY,
                samples: self.count as usize,
            },
        }
    }
}

/// Jackknife estimate of `f` applied to the weighted average of `samples`.
///
/// `combine` forms the weighted sum of samples; `f` maps an averaged sample to the scalar of
/// interest (a ratio of averages, say). Returns f(full average) with the jackknife standard
/// error √((M−1)/M Σ (f₍ₖ₎ − f̄)²) over the M leave-one-out averages.
pub fn jackknife<S, F>(samples: &[(f64, S)], combine: impl Fn(&[(f64, &S)]) -> S, f: F) -> Estimate
where
    F: Fn(&S) -> f64,
{
    let m = samples.len();
    let all: Vec<(f64, &S)> = samples.iter().map(|(w, s)| (*w, s)).collect();
    let full = f(&combine(&all));
    if m < 2 {
        return Estimate {
            mean: full,
            std_error: f64::INFINITY,
            samples: m,
        };
    }
    let mut leave_out = Vec::with_capacity(m);
    let mut subset: Vec<(f64, &S)> = Vec::with_capacity(m - 1);
    for k in 0..m {
        subset.clear();
        subset.extend(
            all.iter()
                .enumerate()
                .filter(|(q, _)| *q != k)
                .map(|(_, s)| *s),
        );
        leave_out.push(f(&combine(&subset)));
    }
    let mean_loo = leave_out.iter().sum::<f64>() / m as f64;
    let var = leave_out
        .iter()
        .map(|v| (v - mean_loo).powi(2))
        .sum::<f64>();
    Estimate {
        mean: full,
        std_error: ((m as f64 - 1.0) / m as f64 * var).sqrt(),
        samples: m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocking_of_white_noise_matches_naive_error() {
        // A deterministic, uncorrelated ±1 sequence from a linear congruential generator.
        let mut state: u64 = 12345;
        let mut b = BlockAverager::new();
        let n = 1 << 16;
        for _ in 0..n {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            b.push(if state >> 63 == 0 { 1.0 } else { -1.0 });
        }
        let e = b.estimate();
        let naive = 1.0 / (n as f64).sqrt();
        assert!((e.std_error / naive - 1.0).abs() < 0.2, "{e:?}");
    }

    #[test]
    fn independent_samples_mean_and_error() {
        let e = Estimate::from_independent(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(e.mean, 2.5);
        // s² = 5/3, s/√4.
        assert!((e.std_error - (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-15);
        assert!(Estimate::from_independent(&[1.0]).std_error.is_infinite());
    }
}

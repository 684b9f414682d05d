//! Statistical estimates: means with standard errors from independent replicas, from
//! Flyvbjerg–Petersen blocking of correlated series, from the jackknife for ratios of
//! averages, and from the Γ-method for ratios of averages over correlated series.
//!
//! The Γ-method follows U. Wolff, Comput. Phys. Commun. 156, 143 (2004), Sec. 3: a ratio of
//! averages is linearised (here by its jackknife pseudo-values), the autocorrelation
//! function Γ(t) of the linearised series is summed up to a window W chosen automatically
//! (the first W at which exp(−W/τ) falls below the noise τ/√(WN) of the sum, τ from
//! τ_int(W) with the stiffness S = 1.5 of his Eq. (52)), and the sum is corrected for the
//! bias of the estimated mean (his Eq. (49)). Unlike blocking it needs no block much longer
//! than the correlation time, so it stays unbiased for series of a few tens of windows with
//! correlations over a few of them, where blocking underestimates the error.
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Estimate {
    /// The estimated value.
    #[cfg_attr(feature = "serde", serde(with = "crate::float_text"))]
    pub mean: f64,
    /// Standard error of `mean` (`stderr` in JSON).
    #[cfg_attr(
        feature = "serde",
        serde(rename = "stderr", with = "crate::float_text")
    )]
    pub std_error: f64,
    /// Number of independent samples behind the error: replicas, blocks, or for a
    /// correlated series its effective number N/(2τ_int); 0 for exact values.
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

/// Prints the mean to the digits its error supports: the error to two significant digits and
/// the mean to the same decimal place, in exponent form outside 10⁻⁴ … 10⁶. Exact values
/// (theory) get six significant digits; an unknown error is `± ?`.
///
/// ```
/// use granular_rheology::Estimate;
/// let e = |mean, std_error| Estimate { mean, std_error, samples: 10 };
/// assert_eq!(e(1.094318, 0.01234).to_string(), "1.094 ± 0.012");
/// assert_eq!(e(168.68378, 1.798).to_string(), "168.7 ± 1.8");
/// assert_eq!(e(2.1876e23, 5.54e21).to_string(), "2.188e23 ± 5.5e21");
/// assert_eq!(Estimate::exact(0.19999999999999998).to_string(), "0.200000");
/// assert_eq!(e(0.5, f64::INFINITY).to_string(), "0.5000 ± ?");
/// ```
impl core::fmt::Display for Estimate {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let (mean, err) = (self.mean, self.std_error);
        let exponent = |x: f64| x.abs().log10().floor() as i32;
        let plain = |x: f64| x == 0.0 || (-4..6).contains(&exponent(x));
        if !mean.is_finite() {
            return write!(f, "{mean}");
        }
        if err == 0.0 || !err.is_finite() {
            let sig = if err == 0.0 { 6 } else { 4 };
            let tail = if err == 0.0 { "" } else { " ± ?" };
            return if plain(mean) {
                let decimals = (sig - 1 - if mean == 0.0 { 0 } else { exponent(mean) }).max(0);
                write!(f, "{mean:.*}{tail}", decimals as usize)
            } else {
                write!(f, "{mean:.*e}{tail}", (sig - 1) as usize)
            };
        }
        // The decimal place of the error's second significant digit.
        let place = exponent(err) - 1;
        if plain(mean) && plain(err) {
            let decimals = (-place).max(0) as usize;
            write!(f, "{mean:.decimals$} ± {err:.decimals$}")
        } else {
            let digits = (if mean == 0.0 { place } else { exponent(mean) } - place).max(0);
            write!(f, "{mean:.*e} ± {err:.1e}", digits as usize)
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

/// Wolff's stiffness S of the automatic window (Comput. Phys. Commun. 156, 143, Eq. (52)): the
/// window ends where S/τ exponential autocorrelation times have passed, balanced against the
/// statistical noise of the sum. His tests show the result insensitive to S between 1 and 2.
const WINDOW_STIFFNESS: f64 = 1.5;

/// The Γ-method's analysis of one quantity over one or more correlated series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Autocorrelation {
    /// Mean over all series.
    pub mean: f64,
    /// Standard error of `mean`, corrected for the autocorrelation.
    pub std_error: f64,
    /// Integrated autocorrelation time τ_int in units of the series' spacing: 1/2 for
    /// uncorrelated values, and not below it (see [`gamma_method`]).
    pub tau_int: f64,
    /// Statistical error of `tau_int` (Wolff's Eq. (42)).
    pub tau_int_error: f64,
    /// The summation window W chosen.
    pub window: usize,
    /// The number of values, all series together.
    pub values: usize,
}

impl Autocorrelation {
    /// The analysis as an [`Estimate`], whose `samples` are the effective number of
    /// independent values N/(2τ_int).
    pub fn estimate(&self) -> Estimate {
        let effective = if self.tau_int > 0.0 {
            (self.values as f64 / (2.0 * self.tau_int)).round() as usize
        } else {
            self.values
        };
        Estimate {
            mean: self.mean,
            std_error: self.std_error,
            samples: effective.clamp(1, self.values.max(1)),
        }
    }
}

/// Mean and standard error of one quantity sampled as several series (replicas), each
/// correlated along itself and independent of the others, by Wolff's Γ-method (see the
/// module notes): Γ(t) is averaged over all pairs at lag t within each series, about the
/// mean of all of them.
///
/// The error is never below the naive one √(Γ(0)/N) (τ_int is at least 1/2): from a few tens
/// of values a sum of Γ that noise drove negative would claim an error several times too
/// small, and for a truly anticorrelated series the naive error is an upper bound.
///
/// With fewer than two values the error is infinite. Where no window up to half the longest
/// series satisfies the criterion, the series are too short for their correlation time and
/// the error at that window, a lower bound, is returned.
pub fn gamma_method(series: &[&[f64]]) -> Autocorrelation {
    let n: usize = series.iter().map(|s| s.len()).sum();
    let mean = series.iter().flat_map(|s| s.iter()).sum::<f64>() / n as f64;
    if n < 2 {
        return Autocorrelation {
            mean: if n == 1 { mean } else { f64::NAN },
            std_error: f64::INFINITY,
            tau_int: f64::NAN,
            tau_int_error: f64::NAN,
            window: 0,
            values: n,
        };
    }
    let longest = series.iter().map(|s| s.len()).max().unwrap_or(0);
    let gamma = |t: usize| -> f64 {
        let (mut sum, mut pairs) = (0.0, 0usize);
        for s in series {
            if s.len() > t {
                sum += s
                    .iter()
                    .zip(&s[t..])
                    .map(|(a, b)| (a - mean) * (b - mean))
                    .sum::<f64>();
                pairs += s.len() - t;
            }
        }
        sum / pairs as f64
    };
    let gamma0 = gamma(0);
    if gamma0 <= 0.0 || !gamma0.is_finite() {
        // A constant series (or a non-finite value): no fluctuation to analyse.
        return Autocorrelation {
            mean,
            std_error: if gamma0 == 0.0 { 0.0 } else { f64::NAN },
            tau_int: 0.5,
            tau_int_error: 0.0,
            window: 0,
            values: n,
        };
    }
    let nf = n as f64;
    let last = (longest / 2).max(1);
    // Without a window that meets the criterion, the sum runs to the last one.
    let mut sum = 0.0;
    let mut window = last;
    for w in 1..=last {
        sum += gamma(w);
        let tau_int = 0.5 + sum / gamma0;
        // τ from τ_int as for a single exponential (Wolff's Eq. (51)); an anticorrelated or
        // uncorrelated sum has no decay to wait for, and the window ends at once.
        let g = if tau_int > 0.5 {
            let tau = WINDOW_STIFFNESS / ((2.0 * tau_int + 1.0) / (2.0 * tau_int - 1.0)).ln();
            (-(w as f64) / tau).exp() - tau / (w as f64 * nf).sqrt()
        } else {
            -1.0
        };
        if g < 0.0 {
            window = w;
            break;
        }
    }
    // Wolff's Eq. (49): the estimated mean biases C_F by a factor 1 − (2W + 1)/N.
    let bias = 1.0 + (2 * window + 1) as f64 / nf;
    let c_f = (gamma0 + 2.0 * sum).max(gamma0) * bias;
    let tau_int = c_f / (2.0 * gamma0 * bias);
    Autocorrelation {
        mean,
        std_error: (c_f / nf).sqrt(),
        tau_int,
        tau_int_error: 2.0 * tau_int * ((window as f64 + 0.5 - tau_int).max(0.0) / nf).sqrt(),
        window,
        values: n,
    }
}

/// Estimate of `f` applied to the weighted average of correlated series of samples (each
/// series one replica, its samples consecutive windows), with the error by the Γ-method.
///
/// The series analysed are the jackknife pseudo-values M f̄ − (M − 1) f₍ₖ₎ of the M samples
/// of all series together, which linearise `f` about the full average; for uncorrelated
/// samples the error agrees with that of [`jackknife`] to within the noise of Γ at the
/// shortest window.
///
/// `combine` must be the weighted mean of its samples with weights normalised to their sum,
/// linear in them (negative weights included): each leave-one-out average is then formed
/// from the full one in constant time, as (W s̄ − w_k s_k)/(W − w_k).
pub fn jackknife_series<S, F>(
    series: &[&[(f64, S)]],
    combine: impl Fn(&[(f64, &S)]) -> S,
    f: F,
) -> Estimate
where
    F: Fn(&S) -> f64,
{
    let all: Vec<(f64, &S)> = series
        .iter()
        .flat_map(|s| s.iter().map(|(w, x)| (*w, x)))
        .collect();
    let m = all.len();
    if m == 0 {
        return Estimate {
            mean: f64::NAN,
            std_error: f64::INFINITY,
            samples: 0,
        };
    }
    let average = combine(&all);
    let full = f(&average);
    if m < 2 {
        return Estimate {
            mean: full,
            std_error: f64::INFINITY,
            samples: m,
        };
    }
    let total: f64 = all.iter().map(|(w, _)| w).sum();
    let mf = m as f64;
    let pseudo: Vec<Vec<f64>> = series
        .iter()
        .map(|s| {
            s.iter()
                .map(|(w, x)| {
                    let rest = total - w;
                    let left_out = f(&combine(&[(total / rest, &average), (-w / rest, x)]));
                    mf * full - (mf - 1.0) * left_out
                })
                .collect()
        })
        .collect();
    let views: Vec<&[f64]> = pseudo.iter().map(Vec::as_slice).collect();
    Estimate {
        mean: full,
        ..gamma_method(&views).estimate()
    }
}

/// How well the errors of independent estimates of one quantity describe their scatter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// The scatter (standard deviation) of the means.
    pub scatter: f64,
    /// The root mean square of the reported standard errors.
    pub rms_error: f64,
    /// `scatter / rms_error`: 1 for calibrated errors, above 1 for errors too small.
    pub ratio: f64,
    /// The statistical uncertainty of `ratio` for calibrated errors, 1/√(2(R − 1)).
    pub ratio_uncertainty: f64,
    /// The fraction of estimates more than two of their errors from the mean of all (4.6 %
    /// for exact Gaussian errors).
    pub beyond_two: f64,
    /// The largest |mean − mean of all| / error.
    pub largest_deviation: f64,
}

impl Calibration {
    /// Whether the ratio is within `k` of its uncertainty of 1.
    pub fn agrees(&self, k: f64) -> bool {
        (self.ratio - 1.0).abs() < k * self.ratio_uncertainty
    }
}

impl core::fmt::Display for Calibration {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "scatter/error = {:.3} ± {:.3}, beyond two errors {:.1} %, largest {:.2}",
            self.ratio,
            self.ratio_uncertainty,
            100.0 * self.beyond_two,
            self.largest_deviation
        )
    }
}

/// The calibration of independent estimates of one quantity (runs with different seeds):
/// the scatter of their means against the errors they reported. `None` for fewer than two.
pub fn calibration(estimates: &[Estimate]) -> Option<Calibration> {
    let r = estimates.len();
    if r < 2 {
        return None;
    }
    let means: Vec<f64> = estimates.iter().map(|e| e.mean).collect();
    let center = Estimate::from_independent(&means);
    let scatter = center.std_error * (r as f64).sqrt();
    let rms_error = (estimates.iter().map(|e| e.std_error.powi(2)).sum::<f64>() / r as f64).sqrt();
    let deviations: Vec<f64> = estimates
        .iter()
        .map(|e| ((e.mean - center.mean) / e.std_error).abs())
        .collect();
    Some(Calibration {
        scatter,
        rms_error,
        ratio: scatter / rms_error,
        ratio_uncertainty: 1.0 / (2.0 * (r as f64 - 1.0)).sqrt(),
        beyond_two: deviations.iter().filter(|&&z| z > 2.0).count() as f64 / r as f64,
        largest_deviation: deviations.iter().fold(0.0f64, |m, &z| m.max(z)),
    })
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

    /// An AR(1) series x_t = ρ x_(t−1) + √(1 − ρ²) ε_t of unit variance, whose integrated
    /// autocorrelation time is (1 + ρ)/(2(1 − ρ)) in closed form.
    fn ar1(rng: &mut rand_pcg::Pcg64, rho: f64, n: usize) -> Vec<f64> {
        use rand_distr::{Distribution, StandardNormal};
        let mut x: f64 = StandardNormal.sample(rng);
        (0..n)
            .map(|_| {
                let e: f64 = StandardNormal.sample(rng);
                x = rho * x + (1.0 - rho * rho).sqrt() * e;
                x
            })
            .collect()
    }

    fn tau_of(rho: f64) -> f64 {
        (1.0 + rho) / (2.0 * (1.0 - rho))
    }

    #[test]
    fn gamma_method_recovers_the_autocorrelation_time_of_a_long_series() {
        use rand::SeedableRng;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        for rho in [0.0, 0.5, 0.8] {
            let x = ar1(&mut rng, rho, 100_000);
            let a = gamma_method(&[&x]);
            let tau = tau_of(rho);
            // The method's own error, plus a floor for the shortest windows, where Wolff's
            // formula for it vanishes with W − τ_int.
            let tolerance = 4.0 * a.tau_int_error + 0.02;
            assert!(
                (a.tau_int - tau).abs() < tolerance,
                "ρ = {rho}: τ_int = {} ± {} against {tau}",
                a.tau_int,
                a.tau_int_error
            );
            // The error of the mean is √(2τ_int/N) for unit variance.
            let expected = (2.0 * tau / 1e5).sqrt();
            assert!(
                (a.std_error / expected - 1.0).abs() < 0.1,
                "ρ = {rho}: {a:?}"
            );
        }
        // Anticorrelated (τ_int = 1/6): the naive error, an upper bound, √3 times the true one.
        let x = ar1(&mut rng, -0.5, 100_000);
        let a = gamma_method(&[&x]);
        assert_eq!(a.tau_int, 0.5);
        assert!(
            (a.std_error / (1.0f64 / 1e5).sqrt() - 1.0).abs() < 0.05,
            "{a:?}"
        );
    }

    /// Scatter of the means of many independent short series over the root mean square of
    /// their estimated errors, and the same with the naive error √(Γ(0)/N).
    fn ar1_calibration(rho: f64, length: usize, series: usize) -> (f64, f64) {
        use rand::SeedableRng;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let (mut means, mut errors2, mut naive2) = (Vec::new(), 0.0, 0.0);
        for _ in 0..series {
            let x = ar1(&mut rng, rho, length);
            let a = gamma_method(&[&x]);
            means.push(a.mean);
            errors2 += a.std_error.powi(2);
            naive2 += Estimate::from_independent(&x).std_error.powi(2);
        }
        let scatter = Estimate::from_independent(&means).std_error * (series as f64).sqrt();
        let n = series as f64;
        (
            scatter / (errors2 / n).sqrt(),
            scatter / (naive2 / n).sqrt(),
        )
    }

    #[test]
    fn gamma_method_errors_are_calibrated_for_short_correlated_series() {
        // 400 series of 40 values with τ_int = 1.5 (the window series of a default run are
        // of this kind): the ratio's statistical error is 1/√800 ≈ 3.5 %, so ±12 % is over
        // three of it. The naive error is √3 too small here, which the test must see.
        let (ratio, naive) = ar1_calibration(0.5, 40, 400);
        assert!((ratio - 1.0).abs() < 0.12, "scatter/error = {ratio}");
        assert!(naive > 1.5, "naive scatter/error = {naive}");
        let (ratio, _) = ar1_calibration(0.0, 40, 400);
        assert!(
            (ratio - 1.0).abs() < 0.12,
            "uncorrelated: scatter/error = {ratio}"
        );
    }

    #[test]
    fn ratio_of_correlated_averages_is_calibrated_and_matches_the_jackknife_when_uncorrelated() {
        use rand::SeedableRng;
        let combine = |samples: &[(f64, &[f64; 2])]| {
            let total: f64 = samples.iter().map(|(w, _)| w).sum();
            samples.iter().fold([0.0; 2], |acc, (w, s)| {
                [acc[0] + w / total * s[0], acc[1] + w / total * s[1]]
            })
        };
        let ratio = |s: &[f64; 2]| s[0] / s[1];
        let mut rng = rand_pcg::Pcg64::seed_from_u64(13);
        let mut means = Vec::new();
        let mut errors2 = 0.0;
        for _ in 0..400 {
            let (a, b) = (ar1(&mut rng, 0.6, 50), ar1(&mut rng, 0.6, 50));
            // Unequal weights, as windows of unequal duration.
            let samples: Vec<(f64, [f64; 2])> = a
                .iter()
                .zip(&b)
                .enumerate()
                .map(|(i, (x, y))| (1.0 + 0.5 * (i % 3) as f64, [2.0 + 0.1 * x, 1.0 + 0.1 * y]))
                .collect();
            let e = jackknife_series(&[&samples], combine, ratio);
            means.push(e.mean);
            errors2 += e.std_error.powi(2);
        }
        let scatter = Estimate::from_independent(&means).std_error * 20.0;
        let calibrated = scatter / (errors2 / 400.0).sqrt();
        assert!(
            (calibrated - 1.0).abs() < 0.12,
            "scatter/error = {calibrated}"
        );

        // Uncorrelated samples in two replicas: the same error as the plain jackknife, to
        // within the noise of Γ(1) (about 1/√N of Γ(0)).
        let a = ar1(&mut rng, 0.0, 2000);
        let samples: Vec<(f64, [f64; 2])> = a
            .chunks(2)
            .map(|c| (1.0, [2.0 + 0.1 * c[0], 1.0 + 0.1 * c[1]]))
            .collect();
        let plain = jackknife(&samples, combine, ratio);
        let (first, second) = samples.split_at(400);
        let series = jackknife_series(&[first, second], combine, ratio);
        assert!((series.mean - plain.mean).abs() < 1e-12);
        assert!(
            (series.std_error / plain.std_error - 1.0).abs() < 0.1,
            "{series:?} against {plain:?}"
        );
    }

    #[test]
    fn calibration_of_known_estimates() {
        let e = |mean| Estimate {
            mean,
            std_error: 1.0,
            samples: 10,
        };
        let c = calibration(&[e(1.0), e(2.0), e(3.0), e(4.0), e(7.5)]).unwrap();
        // Mean 3.5; deviations 2.5, 1.5, 0.5, 0.5, 4; sample variance 25/4.
        assert!((c.scatter - 2.5).abs() < 1e-12);
        assert_eq!(c.rms_error, 1.0);
        assert!((c.ratio_uncertainty - 1.0 / 8.0f64.sqrt()).abs() < 1e-15);
        assert_eq!(c.beyond_two, 0.4);
        assert_eq!(c.largest_deviation, 4.0);
        assert!(calibration(&[e(1.0)]).is_none());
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

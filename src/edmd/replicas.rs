//! Independent boxes of one state point in parallel ([`EdmdConfig::replicas`]).
//!
//! A single box uses one core. Boxes that start from independent initial states are
//! independent runs of the same state point, so they run side by side on the rayon pool and
//! combine as ESMC's replicas do ([`crate::replicas::combine_replicas`]): the error bar is
//! the larger of the scatter between the box means and the Γ-method error of all boxes'
//! windows, so a transient or a finite-size effect that differs from box to box shows in it.

use super::{Edmd, EdmdConfig};
use crate::collision::EnskogCollision;
use crate::dim::{Dim, Dimension};
use crate::error::Result;
use crate::mixture::Mixture;
use crate::observe::ReducedUnits;
use crate::replicas::{combine_replicas, finished_replicas, in_parallel};
use crate::run::{RunPlan, RunReport};
use crate::shear::ShearState;
use crate::solver::Solver;

/// The seed of box `r`: the configured seed for box 0, so that one box is the run it always
/// was, and a SplitMix64 step of (seed, r) for the others.
pub(crate) fn box_seed(seed: u64, r: usize) -> u64 {
    if r == 0 {
        return seed;
    }
    let mut z = seed ^ (r as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl<const D: usize, K, S> Edmd<D, K, S>
where
    Dim<D>: Dimension,
    K: EnskogCollision + Clone,
    S: ShearState<D>,
{
    /// Runs `config.replicas` independent boxes of `config.particles` particles in
    /// parallel under `plan` and combines their reports.
    ///
    /// ```
    /// use granular_rheology::prelude::*;
    /// let mix = DiscreteMixture::<2>::binary().mass_ratio(4.0).restitution(0.9)
    ///     .packing_fraction(0.2).build()?;
    /// let config = EdmdConfig { particles: 200, replicas: 2, ..EdmdConfig::default() };
    /// let plan = RunPlan::steady_state().warm_up(20.0).measure(20.0).windows(4)
    ///     .require_steady(false);
    /// let report = Edmd::run_replicas(&mix, UniformShear::new(1.0)?, SmoothInelastic, config, &plan)?;
    /// // Eight windows: four from each box.
    /// assert_eq!(report.windows.len(), 8);
    /// # Ok::<(), granular_rheology::Error>(())
    /// ```
    ///
    /// Errors: those of [`Edmd::with_rule`] and of a run, from any box.
    pub fn run_replicas<M: Mixture<D> + Sync + ?Sized>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EdmdConfig,
        plan: &RunPlan,
    ) -> Result<RunReport<D>> {
        Self::run_replicas_inspected(mixture, shear, rule, config, plan, |_| ())
            .map(|(report, _)| report)
    }

    /// As [`Edmd::run_replicas`], with `inspect(&box)` of every box after its run (its
    /// homogeneity, its event counts) returned beside the report in box order. After a stop,
    /// boxes without a finished window are left out, with their inspections.
    pub fn run_replicas_inspected<M, T, F>(
        mixture: &M,
        shear: S,
        rule: K,
        config: EdmdConfig,
        plan: &RunPlan,
        inspect: F,
    ) -> Result<(RunReport<D>, Vec<T>)>
    where
        M: Mixture<D> + Sync + ?Sized,
        T: Send,
        F: Fn(&Self) -> T + Sync,
    {
        config.validate()?;
        let started = std::time::Instant::now();
        let results = in_parallel(config.replicas, |r| -> Result<(RunReport<D>, T)> {
            let one = EdmdConfig {
                seed: box_seed(config.seed, r),
                replicas: 1,
                ..config.clone()
            };
            let mut md = Self::with_rule(mixture, shear, rule.clone(), one)?;
            let report = Solver::run(&mut md, plan, &mut ())?;
            Ok((report, inspect(&md)))
        });
        let (kept, dropped) = finished_replicas(results, plan.stop.is_stopped(), |(r, _)| r)?;
        let (reports, inspected): (Vec<RunReport<D>>, Vec<T>) = kept.into_iter().unzip();
        let (warm, measure) = reports.iter().fold((0.0, 0.0), |(w, m), r| {
            (
                w + r.counters.warm_up_seconds,
                m + r.counters.measure_seconds,
            )
        });
        let mut combined = combine_replicas(&ReducedUnits::of(mixture), reports)?;
        combined.stopped |= dropped;
        // With more boxes than threads the slowest box is not the wall time: split the
        // measured wall time between the stages in proportion to the boxes' own.
        let wall = started.elapsed().as_secs_f64();
        if warm + measure > 0.0 {
            combined.counters.warm_up_seconds = wall * warm / (warm + measure);
            combined.counters.measure_seconds = wall * measure / (warm + measure);
        }
        Ok((combined, inspected))
    }
}

#[cfg(test)]
mod tests {
    use super::box_seed;

    #[test]
    fn box_seeds_are_distinct_and_box_zero_keeps_the_seed() {
        assert_eq!(box_seed(2006, 0), 2006);
        let seeds: std::collections::HashSet<u64> = (0..1000).map(|r| box_seed(2006, r)).collect();
        assert_eq!(seeds.len(), 1000);
    }
}

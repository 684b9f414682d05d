//! The one way to set up an ESMC solver: `Esmc::builder(&mixture)`, then the rule, the
//! imposed state and the configuration, in the same order as for MD.

use crate::collision::{EnskogCollision, SmoothInelastic};
use crate::dim::{Dim, Dimension};
use crate::error::Result;
use crate::esmc::{Esmc, EsmcConfig};
use crate::mixture::Mixture;
use crate::observe::Observer;
use crate::run::{RunPlan, RunReport};
use crate::shear::{ShearState, UniformShear};

/// Sets up an [`Esmc`] solver or a set of replicas; made by [`Esmc::builder`].
///
/// The rule defaults to [`SmoothInelastic`], the state to uniform shear at a = 1, the
/// configuration to [`EsmcConfig::default`] and the replica to stream 0. Each setter may
/// change the solver's type, so a user rule or the cooling state needs no type annotation:
///
/// ```
/// use granular_rheology::prelude::*;
/// let mix = DiscreteMixture::<3>::binary().mass_ratio(2.0).restitution(0.8).build()?;
/// let report = Esmc::builder(&mix)
///     .rule(Viscoelastic::new(0.1)?)
///     .shear(HomogeneousCooling)
///     .config(EsmcConfig { particles: 2000, replicas: 2, ..EsmcConfig::default() })
///     .run_replicas(&RunPlan::steady_state().warm_up(5.0).measure(10.0).windows(4))?;
/// assert!(report.rheology.reduced_cooling_rate.mean > 0.0);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct EsmcBuilder<'a, const D: usize, M: ?Sized, K, S> {
    mixture: &'a M,
    rule: K,
    shear: S,
    config: EsmcConfig,
    replica: u64,
}

impl<const D: usize> Esmc<D>
where
    Dim<D>: Dimension,
{
    /// Starts setting up a solver for `mixture`.
    pub fn builder<M: Mixture<D> + ?Sized>(
        mixture: &M,
    ) -> EsmcBuilder<'_, D, M, SmoothInelastic, UniformShear> {
        EsmcBuilder {
            mixture,
            rule: SmoothInelastic,
            shear: UniformShear::UNIT,
            config: EsmcConfig::default(),
            replica: 0,
        }
    }
}

impl<'a, const D: usize, M, K, S> EsmcBuilder<'a, D, M, K, S>
where
    Dim<D>: Dimension,
    M: Mixture<D> + ?Sized,
    K: EnskogCollision + Clone,
    S: ShearState<D>,
{
    /// The collision rule.
    pub fn rule<R: EnskogCollision + Clone>(self, rule: R) -> EsmcBuilder<'a, D, M, R, S> {
        EsmcBuilder {
            mixture: self.mixture,
            rule,
            shear: self.shear,
            config: self.config,
            replica: self.replica,
        }
    }

    /// The imposed state: [`UniformShear`] or [`crate::HomogeneousCooling`].
    pub fn shear<T: ShearState<D>>(self, shear: T) -> EsmcBuilder<'a, D, M, K, T> {
        EsmcBuilder {
            mixture: self.mixture,
            rule: self.rule,
            shear,
            config: self.config,
            replica: self.replica,
        }
    }

    /// The configuration.
    pub fn config(mut self, config: EsmcConfig) -> Self {
        self.config = config;
        self
    }

    /// The random stream of [`EsmcConfig::seed`] a single solver draws from (default 0);
    /// replica r of [`EsmcBuilder::run_replicas`] uses stream r.
    pub fn replica(mut self, replica: u64) -> Self {
        self.replica = replica;
        self
    }

    /// One solver. Errors: a bad configuration or mixture, too few particles for a
    /// species.
    pub fn build(self) -> Result<Esmc<D, K, S>> {
        Esmc::with_rule(
            self.mixture,
            self.shear,
            self.rule,
            self.config,
            self.replica,
        )
    }

    /// Runs [`EsmcConfig::replicas`] independent replicas (in parallel with the `rayon`
    /// feature) and combines them: [`Esmc::run_replicas`].
    pub fn run_replicas(self, plan: &RunPlan) -> Result<RunReport<D>>
    where
        M: Sync,
    {
        Esmc::run_replicas(self.mixture, self.shear, self.rule, self.config, plan)
    }

    /// As [`EsmcBuilder::run_replicas`], with one observer per replica from
    /// `make_observer(replica)`; returns them beside the report, in replica order.
    pub fn run_replicas_observed<O, F>(
        self,
        plan: &RunPlan,
        make_observer: F,
    ) -> Result<(RunReport<D>, Vec<O>)>
    where
        M: Sync,
        O: Observer<D> + Send,
        F: Fn(usize) -> O + Sync,
    {
        Esmc::run_replicas_observed(
            self.mixture,
            self.shear,
            self.rule,
            self.config,
            plan,
            make_observer,
        )
    }
}

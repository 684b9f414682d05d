//! The one way to set up an ESMC solver: `Esmc::builder(&mixture)`, then the rule, the
//! imposed state and the configuration, in the same order as for MD, and if wanted the
//! initial velocities.

use crate::collision::{EnskogCollision, SmoothInelastic};
use crate::dim::{Dim, Dimension, VecD, Vector};
use crate::error::{Error, Result};
use crate::esmc::{Esmc, EsmcConfig};
use crate::mixture::{Mixture, PairTable};
use crate::observe::Observer;
use crate::run::{RunPlan, RunReport};
use crate::shear::{ShearState, UniformShear};

/// Sets up an [`Esmc`] solver or a set of replicas; made by [`Esmc::builder`].
///
/// The rule defaults to [`SmoothInelastic`], the state to uniform shear at a = 1, the
/// configuration to [`EsmcConfig::default`], the replica to stream 0 and the initial
/// velocities to a Maxwellian draw ([`EsmcBuilder::velocities`] gives them instead). Each
/// setter may change the solver's type, so a user rule or the cooling state needs no type
/// annotation:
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
pub struct EsmcBuilder<'a, const D: usize, M: ?Sized, K, S>
where
    Dim<D>: Dimension,
{
    mixture: &'a M,
    rule: K,
    shear: S,
    config: EsmcConfig,
    replica: u64,
    velocities: Option<Vec<VecD<D>>>,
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
            velocities: None,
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
            velocities: self.velocities,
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
            velocities: self.velocities,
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

    /// The initial peculiar velocities, instead of a Maxwellian draw: one per particle in
    /// species order, [`Esmc::species_counts`] of each species one after another (the
    /// largest-remainder apportionment of [`EsmcConfig::particles`] by the mole fractions;
    /// ask a built solver, or take [`Esmc::velocities`] of one). They are taken as they are:
    /// the initial temperature is theirs ([`EsmcConfig::initial_temperature`] is then
    /// ignored, and a rescaling run keeps theirs), and the random streams are the same as
    /// without them, less the draw.
    ///
    /// [`EsmcBuilder::build`] refuses them with [`Error::InitialState`] when their number is
    /// not N, a component is not finite, all are zero, or the total momentum Σ m V is not
    /// zero to within 1e-9 of Σ m |V| (subtract the drift Σ m V / Σ m from each).
    ///
    /// ```
    /// use granular_rheology::prelude::*;
    /// let mix = DiscreteMixture::<2>::binary().mass_ratio(2.0).restitution(0.9).build()?;
    /// let config = EsmcConfig { particles: 1000, ..EsmcConfig::default() };
    /// let first = Esmc::builder(&mix).config(config).build()?;
    /// // The same velocities, on another random stream.
    /// let second = Esmc::builder(&mix).config(config).replica(3)
    ///     .velocities(first.velocities().to_vec()).build()?;
    /// assert_eq!(second.velocities(), first.velocities());
    /// # Ok::<(), granular_rheology::Error>(())
    /// ```
    pub fn velocities(mut self, velocities: Vec<VecD<D>>) -> Self {
        self.velocities = Some(velocities);
        self
    }

    /// One solver. Errors: a bad configuration or mixture, too few particles for a
    /// species, refused initial velocities ([`EsmcBuilder::velocities`]).
    pub fn build(self) -> Result<Esmc<D, K, S>> {
        Esmc::construct(
            self.mixture,
            self.shear,
            self.rule,
            self.config,
            self.replica,
            self.velocities,
        )
    }

    /// Runs [`EsmcConfig::replicas`] independent replicas (in parallel with the `rayon`
    /// feature) and combines them: [`Esmc::run_replicas`]. With
    /// [`EsmcBuilder::velocities`], every replica starts from them, on its own stream.
    pub fn run_replicas(self, plan: &RunPlan) -> Result<RunReport<D>>
    where
        M: Sync,
    {
        self.run_replicas_observed(plan, |_| ())
            .map(|(report, _)| report)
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
        Esmc::replicas_observed(
            self.mixture,
            self.shear,
            self.rule,
            self.config,
            self.velocities.as_deref(),
            plan,
            make_observer,
        )
    }
}

/// A user's initial velocities checked against the species `counts` stored at `offsets`
/// ([`EsmcBuilder::velocities`]), with their temperature.
pub(super) fn check_velocities<const D: usize>(
    velocities: Vec<VecD<D>>,
    counts: &[usize],
    offsets: &[usize],
    table: &PairTable,
) -> Result<(Vec<VecD<D>>, f64)>
where
    Dim<D>: Dimension,
{
    use crate::user_state::{check_count, check_finite, check_momentum};
    check_count("velocities", velocities.len(), counts)?;
    check_finite::<D>("velocities", &velocities)?;
    check_momentum::<D>(&velocities, offsets, table.masses())?;
    let mut energy = 0.0;
    for (i, &m) in table.masses().iter().enumerate() {
        energy += m * velocities[offsets[i]..offsets[i + 1]]
            .iter()
            .map(|v| v.length_squared())
            .sum::<f64>();
    }
    let temperature = energy / (D as f64 * velocities.len() as f64);
    if !(temperature > 0.0 && temperature.is_finite()) {
        return Err(Error::InitialState {
            name: "velocities",
            problem: format!("their temperature is {temperature:e}"),
            fix: "give velocities of a finite, positive temperature (not all at rest)",
        });
    }
    Ok((velocities, temperature))
}

//! The one way to set up an MD solver: `Edmd::builder(&mixture)`, then the rule, the imposed
//! state, the configuration and, if wanted, a queue of the user's own and the initial
//! state, in the same order as for ESMC.

use crate::collision::{EnskogCollision, SmoothInelastic};
use crate::dim::{Dim, Dimension, VecD};
use crate::edmd::{Edmd, EdmdConfig, EventQueue, QueueSelect};
use crate::error::Result;
use crate::mixture::Mixture;
use crate::shear::{ShearState, UniformShear};

/// Where the builder's event queue comes from.
pub trait QueueSource {
    /// The queue type the solver gets.
    type Queue: EventQueue;
    /// The queue for a solver with configuration `config`.
    fn into_queue(self, config: &EdmdConfig) -> Self::Queue;
}

/// The queue [`EdmdConfig::queue`] names (the builder's default).
#[derive(Debug, Clone, Copy, Default)]
pub struct ConfiguredQueue;

impl QueueSource for ConfiguredQueue {
    type Queue = QueueSelect;
    fn into_queue(self, config: &EdmdConfig) -> QueueSelect {
        QueueSelect::new(config.queue)
    }
}

/// A queue given to [`EdmdBuilder::queue`].
#[derive(Debug, Clone)]
pub struct GivenQueue<Q>(Q);

impl<Q: EventQueue> QueueSource for GivenQueue<Q> {
    type Queue = Q;
    fn into_queue(self, _config: &EdmdConfig) -> Q {
        self.0
    }
}

/// Sets up an [`Edmd`] solver; made by [`Edmd::builder`].
///
/// The rule defaults to [`SmoothInelastic`], the state to uniform shear at a = 1, the
/// configuration to [`EdmdConfig::default`], the queue to the one the configuration names,
/// and the initial state to the configuration's random or lattice start
/// ([`EdmdBuilder::initial_state`] gives one instead).
///
/// ```
/// use granular_rheology::prelude::*;
/// let mix = DiscreteMixture::<2>::binary().mass_ratio(2.0).restitution(0.9)
///     .packing_fraction(0.1).build()?;
/// let md = Edmd::builder(&mix)
///     .rule(Viscoelastic::new(0.05)?)
///     .shear(HomogeneousCooling)
///     .config(EdmdConfig { particles: 400, ..EdmdConfig::default() })
///     .build()?;
/// assert_eq!(md.particles(), 400);
/// # Ok::<(), granular_rheology::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct EdmdBuilder<'a, const D: usize, M: ?Sized, K, S, Q>
where
    Dim<D>: Dimension,
{
    mixture: &'a M,
    rule: K,
    shear: S,
    config: EdmdConfig,
    queue: Q,
    initial: Option<(Vec<VecD<D>>, Vec<VecD<D>>)>,
}

impl<const D: usize> Edmd<D>
where
    Dim<D>: Dimension,
{
    /// Starts setting up a solver for `mixture`.
    pub fn builder<M: Mixture<D> + ?Sized>(
        mixture: &M,
    ) -> EdmdBuilder<'_, D, M, SmoothInelastic, UniformShear, ConfiguredQueue> {
        EdmdBuilder {
            mixture,
            rule: SmoothInelastic,
            shear: UniformShear::UNIT,
            config: EdmdConfig::default(),
            queue: ConfiguredQueue,
            initial: None,
        }
    }
}

impl<'a, const D: usize, M, K, S, Q> EdmdBuilder<'a, D, M, K, S, Q>
where
    Dim<D>: Dimension,
    M: Mixture<D> + ?Sized,
    K: EnskogCollision,
    S: ShearState<D>,
    Q: QueueSource,
{
    /// The collision rule.
    pub fn rule<R: EnskogCollision>(self, rule: R) -> EdmdBuilder<'a, D, M, R, S, Q> {
        EdmdBuilder {
            mixture: self.mixture,
            rule,
            shear: self.shear,
            config: self.config,
            queue: self.queue,
            initial: self.initial,
        }
    }

    /// The imposed state: [`UniformShear`] or [`crate::HomogeneousCooling`].
    pub fn shear<T: ShearState<D>>(self, shear: T) -> EdmdBuilder<'a, D, M, K, T, Q> {
        EdmdBuilder {
            mixture: self.mixture,
            rule: self.rule,
            shear,
            config: self.config,
            queue: self.queue,
            initial: self.initial,
        }
    }

    /// The configuration.
    pub fn config(mut self, config: EdmdConfig) -> Self {
        self.config = config;
        self
    }

    /// An event queue of any [`EventQueue`] type ([`EdmdConfig::queue`] is then ignored).
    pub fn queue<E: EventQueue>(self, queue: E) -> EdmdBuilder<'a, D, M, K, S, GivenQueue<E>> {
        EdmdBuilder {
            mixture: self.mixture,
            rule: self.rule,
            shear: self.shear,
            config: self.config,
            queue: GivenQueue(queue),
            initial: self.initial,
        }
    }

    /// The initial state, instead of the configuration's start: the positions and the
    /// *peculiar* velocities V = v − a (y − L_y/2) x̂ (the frame of [`crate::Snapshot`]), one
    /// of each per particle in species order, [`Edmd::species_counts`] of each species one
    /// after another. The positions lie in the box [0, L_a) along each axis, whose lengths
    /// depend on N and the mixture only: [`Edmd::box_for`] gives them with the species
    /// counts, as do [`Edmd::box_lengths`] and [`Edmd::species_counts`] of a built solver.
    /// [`Edmd::positions`] and [`Edmd::peculiar_velocities`] of a solver give a state back.
    ///
    /// The state is taken as it is, at time 0: no melting, the temperature its own
    /// ([`EdmdConfig::temperature`], [`EdmdConfig::seed`] and
    /// [`EdmdConfig::melt_collisions`] are not used). A running solver is continued exactly
    /// by a checkpoint (the `serde` feature), not by its state: the state holds neither the
    /// time, nor the Lees–Edwards offset, nor the event queue.
    ///
    /// [`EdmdBuilder::build`] refuses it with [`Error::InitialState`] when there are not N
    /// positions or velocities, a value is not finite, a position lies outside the box, two
    /// particles overlap by more than 1e-9 of their contact distance, the total momentum
    /// Σ m V is not zero to within 1e-9 of Σ m |V| (subtract the drift Σ m V / Σ m from each
    /// velocity), or the temperature is zero.
    ///
    /// ```
    /// use granular_rheology::prelude::*;
    /// let mix = DiscreteMixture::<2>::binary().mass_ratio(2.0).restitution(0.9)
    ///     .packing_fraction(0.2).build()?;
    /// let config = EdmdConfig { particles: 200, ..EdmdConfig::default() };
    /// let first = Edmd::builder(&mix).shear(HomogeneousCooling).config(config.clone())
    ///     .build()?;
    /// let mut second = Edmd::builder(&mix).shear(HomogeneousCooling).config(config)
    ///     .initial_state(first.positions(), first.peculiar_velocities())
    ///     .build()?;
    /// let mut first = first;
    /// // The same state: the same events.
    /// for _ in 0..100 {
    ///     assert_eq!(first.next_event()?, second.next_event()?);
    /// }
    /// # Ok::<(), granular_rheology::Error>(())
    /// ```
    ///
    /// [`Error::InitialState`]: crate::Error::InitialState
    pub fn initial_state(mut self, positions: Vec<VecD<D>>, velocities: Vec<VecD<D>>) -> Self {
        self.initial = Some((positions, velocities));
        self
    }

    /// The solver, with its initial state built and (from a lattice) melted, or the given
    /// one checked: see [`Edmd::with_queue`] and [`EdmdBuilder::initial_state`] for the
    /// errors.
    pub fn build(self) -> Result<Edmd<D, K, S, Q::Queue>> {
        let queue = self.queue.into_queue(&self.config);
        Edmd::construct(
            self.mixture,
            self.shear,
            self.rule,
            self.config,
            queue,
            self.initial,
        )
    }
}

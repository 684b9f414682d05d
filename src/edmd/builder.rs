//! The one way to set up an MD solver: `Edmd::builder(&mixture)`, then the rule, the imposed
//! state, the configuration and, if wanted, a queue of the user's own, in the same order as
//! for ESMC.

use crate::collision::{EnskogCollision, SmoothInelastic};
use crate::dim::{Dim, Dimension};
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
/// configuration to [`EdmdConfig::default`], the queue to the one the configuration names.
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
pub struct EdmdBuilder<'a, const D: usize, M: ?Sized, K, S, Q> {
    mixture: &'a M,
    rule: K,
    shear: S,
    config: EdmdConfig,
    queue: Q,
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
        }
    }

    /// The solver, with its initial state built and (from a lattice) melted: see
    /// [`Edmd::with_queue`] for the errors.
    pub fn build(self) -> Result<Edmd<D, K, S, Q::Queue>> {
        let queue = self.queue.into_queue(&self.config);
        Edmd::with_queue(self.mixture, self.shear, self.rule, self.config, queue)
    }
}

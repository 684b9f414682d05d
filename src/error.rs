//! The crate's one error type.
//!
//! Constructors validate their input and return [`Result`]; solvers report physical failures
//! (no steady state, inelastic collapse, overlaps, non-finite values) through the same enum so
//! a driver matches on one type. Every variant says how to fix it.

/// Everything that can go wrong in granular-rheology.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is outside its allowed range.
    ///
    /// Fix: pass a value inside `expected`; the message names the parameter.
    #[error("{name} = {value} is out of range: expected {expected}")]
    OutOfRange {
        /// The parameter, as the builder or config field names it.
        name: &'static str,
        /// The value that was passed.
        value: f64,
        /// The allowed range, in words.
        expected: &'static str,
    },

    /// The mole fractions do not sum to 1.
    ///
    /// Fix: give mole fractions that sum to 1 (to within 1e-9), or give relative amounts and
    /// normalise them yourself.
    #[error("mole fractions sum to {sum}, not 1 (allowed deviation 1e-9)")]
    Composition {
        /// The sum that was found.
        sum: f64,
    },

    /// The restitution matrix is not symmetric.
    ///
    /// Fix: alpha_ij and alpha_ji describe the same collision and must be equal.
    #[error(
        "restitution matrix is asymmetric: alpha[{i}][{j}] = {alpha_ij} but alpha[{j}][{i}] = {alpha_ji}"
    )]
    AsymmetricRestitution {
        /// First species index.
        i: usize,
        /// Second species index.
        j: usize,
        /// alpha_ij.
        alpha_ij: f64,
        /// alpha_ji.
        alpha_ji: f64,
    },

    /// A per-species or per-pair table has the wrong size, or the mixture has no species.
    ///
    /// Fix: give one entry per species (or an s×s table for pair quantities).
    #[error("{name} has {found} entries, expected {expected}")]
    Shape {
        /// The table or list.
        name: &'static str,
        /// Entries found.
        found: usize,
        /// Entries expected.
        expected: usize,
    },

    /// Two particles overlap beyond rounding.
    ///
    /// Fix: this is a solver bug or an infeasible initial state; report it with the seed.
    #[error("particles {k} and {l} overlap by {depth:e} at t = {time}")]
    Overlap {
        /// First particle.
        k: usize,
        /// Second particle.
        l: usize,
        /// Overlap depth, in units of length.
        depth: f64,
        /// Time at which it was found.
        time: f64,
    },

    /// The event-driven dynamics collapsed: infinitely many collisions in finite time.
    ///
    /// Fix: enable the collapse guard (the TC model, `EdmdConfig::collapse_guard`), or raise
    /// the restitution coefficient.
    #[error(
        "inelastic collapse: {events} events in {window:e} time units; set the collapse guard \
         (TC model, EdmdConfig::collapse_guard) to a contact duration t_c well below the mean \
         free time, or raise the restitution"
    )]
    InelasticCollapse {
        /// Events in the window.
        events: u64,
        /// Length of the window.
        window: f64,
    },

    /// The run has no steady state (for example elastic particles under shear heat forever),
    /// or has not reached it yet.
    ///
    /// Fix: use restitution < 1 under shear, or measure the transient with zero warm-up. With
    /// weak dissipation (α near 1), a slowly relaxing heavy species or a dense packing that
    /// orders under shear, the steady state is reached slowly: lengthen the warm-up, or start
    /// near the steady temperature (`EdmdConfig::temperature`).
    #[error(
        "no steady state by t = {time}: temperature drifts by {rate:e} per unit time \
         (elastic particles under shear have none; otherwise lengthen the warm-up or start \
         nearer the steady temperature)"
    )]
    NotSteady {
        /// Time reached.
        time: f64,
        /// Relative temperature drift rate (1/T dT/dt) at the end of the run.
        rate: f64,
    },

    /// A freely cooling run has lost so much energy that its speeds can no longer be
    /// resolved in floating point.
    ///
    /// Fix: measure the homogeneous cooling state in its scaled form
    /// (`TemperatureControl::Rescale`, the default without shear), or end the free run
    /// earlier.
    #[error(
        "temperature {temperature:e} at t = {time:e}: free cooling has taken the speeds below \
         what floating point resolves; measure the scaled cooling state \
         (TemperatureControl::Rescale) or end the run earlier"
    )]
    TemperatureUnderflow {
        /// The mixture temperature reached.
        temperature: f64,
        /// Time at which it was found.
        time: f64,
    },

    /// A quantity became NaN or infinite.
    ///
    /// Fix: this points at an input outside the model's range or a solver bug; report the
    /// seed and parameters.
    #[error("non-finite {quantity} at t = {time}")]
    NonFinite {
        /// Which quantity.
        quantity: &'static str,
        /// Time at which it was found.
        time: f64,
    },

    /// A particle configuration cannot be built at the requested packing.
    ///
    /// Fix: lower the packing fraction, or use more particles so the box holds the lattice.
    #[error("cannot place {particles} particles at packing fraction {packing_fraction}: {reason}")]
    InfeasiblePacking {
        /// Particles requested.
        particles: usize,
        /// Packing fraction requested.
        packing_fraction: f64,
        /// What went wrong.
        reason: &'static str,
    },

    /// A user's initial state ([`crate::EsmcBuilder::velocities`],
    /// [`crate::EdmdBuilder::initial_state`]) is refused.
    ///
    /// Fix: as the message says; it names the argument and the particle at fault, numbered
    /// in species order.
    #[error("{name}: {problem}; {fix}")]
    InitialState {
        /// The builder argument at fault: `velocities` or `positions`.
        name: &'static str,
        /// What is wrong, with the particle and the value concerned.
        problem: String,
        /// How to fix it.
        fix: &'static str,
    },

    /// A numerical solve (root finding, fixed point) did not converge.
    ///
    /// Fix: the parameters are outside the range where the approximation has a solution; the
    /// message says which equation failed.
    #[error("{what} did not converge: {detail}")]
    NoConvergence {
        /// The equation being solved.
        what: &'static str,
        /// Residual or bracket information.
        detail: String,
    },

    /// Too few samples for an error estimate.
    ///
    /// Fix: measure longer, or use more blocks or replicas.
    #[error("{what} needs at least {needed} samples, got {found}")]
    TooFewSamples {
        /// The estimate.
        what: &'static str,
        /// Samples needed.
        needed: usize,
        /// Samples found.
        found: usize,
    },

    /// A solver was given a model it does not simulate.
    ///
    /// Fix: as the message says. Event-driven MD moves real hard particles, so the Boltzmann
    /// limit of a mixture (χ_ij = 1, no collisional transfer), a limit of kinetic theory, has
    /// no MD counterpart; ESMC and the theory module take it, and MD approaches it only at
    /// low packing fractions.
    #[error("{solver} cannot simulate {what}: {fix}")]
    NotModelled {
        /// The solver.
        solver: &'static str,
        /// What was asked of it.
        what: &'static str,
        /// What to do instead.
        fix: &'static str,
    },

    /// A collision rule that carries per-species data of its own was built for another
    /// mixture than the solver's.
    ///
    /// Fix: build the rule from the mixture the solver runs.
    #[error(
        "the {rule} rule does not fit this mixture: {reason}; build it from the mixture the solver runs"
    )]
    RuleMismatch {
        /// The rule.
        rule: &'static str,
        /// What differs.
        reason: String,
    },

    /// A file could not be read or written, or holds a line that is not a sweep record.
    ///
    /// Fix: check that the path exists and is writable (for sweep output, that its folder
    /// can be created); a damaged sweep file can be repaired by deleting the offending line,
    /// whose point is then run again on resume.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong, with the operating system's message.
        message: String,
    },

    /// A sweep file belongs to a different sweep (its fingerprint differs), so resuming into
    /// it or merging it would mix results of different descriptions.
    ///
    /// Fix: resume with exactly the sweep that wrote the file (same points, methods, settings
    /// and seed), write to a fresh output folder, or merge only the shards of one sweep.
    #[error("{path} belongs to sweep {found}, expected sweep {expected}")]
    SweepMismatch {
        /// The file holding the foreign record.
        path: String,
        /// Fingerprint of the sweep being run or merged.
        expected: String,
        /// Fingerprint found in the file.
        found: String,
    },

    /// A text input (a flag's value, a field of a mixture file) does not have the expected
    /// form.
    ///
    /// Fix: write it as `expected` shows.
    #[error("{name}: '{value}' is not valid: expected {expected}")]
    InvalidInput {
        /// The flag or field.
        name: &'static str,
        /// The text given.
        value: String,
        /// The form it must have.
        expected: &'static str,
    },

    /// A run would need more memory, or more work, than the machine can give it; refused
    /// before anything is allocated.
    ///
    /// Fix: lower the parameter named (for particles, the estimate is `particles ×
    /// bytes_per_particle`, for every replica that runs at once), or run on a larger machine.
    #[error("{name} = {value} is too large: {reason}")]
    TooLarge {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The estimate against the limit, with the limit's source.
        reason: String,
    },

    /// A sweep description is inconsistent (a duplicate point or method label, an empty
    /// sweep, a shard outside 0..n).
    ///
    /// Fix: the message names the offending entry; remove the duplicate or correct it.
    #[error("invalid sweep: {reason}")]
    InvalidSweep {
        /// What is wrong.
        reason: String,
    },
}

/// `Result` with the crate's [`Error`].
pub type Result<T, E = Error> = core::result::Result<T, E>;

/// Returns `Ok(value)` when `value` is finite and satisfies `ok`, else an
/// [`Error::OutOfRange`] naming the parameter.
pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<f64> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            name,
            value,
            expected,
        })
    }
}

//! Parameter sweeps: many state points by several methods, run in parallel, written point by
//! point to CSV and JSON lines, resumable, shardable across a cluster job array.
//!
//! A [`Sweep`] is a list of binary-mixture [`StatePoint`]s (d, φ, α_ij, m_1/m_2, σ_1/σ_2,
//! x_1, shear rate, Boltzmann flag) times a list of [`MethodSpec`]s (ESMC, event-driven MD,
//! Grad's dilute theory, Navier–Stokes Enskog theory, each with its run settings). Every
//! combination is a task with an index (method-major: all points of the first method, then
//! all points of the second, ...), a key (method label and state point, see
//! [`Sweep::task_key`]) and a seed derived from the sweep seed and the key, so a point rerun
//! alone ([`Sweep::run_task`]) gives the same numbers bit for bit, whatever else the sweep
//! holds and in whatever order the points run.
//!
//! ```no_run
//! use granular_rheology::sweep::{EsmcSettings, MethodSpec, StatePoint, Sweep, SweepFiles};
//!
//! // The paper's Fig. 1: 2D, φ = 0.05, α = 0.9, x1 = 1/2, equal sizes, m1/m2 from 1 to 10.
//! let base = StatePoint::new(2).packing_fraction(0.05).restitution(0.9);
//! let sweep = Sweep::new(2006)
//!     .points([1.0, 2.0, 4.0, 6.0, 8.0, 10.0].map(|m| base.mass_ratio(m)))
//!     .method(MethodSpec::grad())
//!     .method(MethodSpec::esmc(EsmcSettings::quick()));
//! let summary = sweep.runner().run(&SweepFiles::in_dir("out", "fig1"))?;
//! println!("{summary}");
//! # Ok::<(), granular_rheology::Error>(())
//! ```
//!
//! # Output
//!
//! Each finished point is appended at once to both files and flushed:
//! - `STEM.jsonl`: one JSON object per line ([`SweepRecord::to_json`]) with `fingerprint`,
//!   `index`, `key`, `label`, `method`, `seed`, `point` (`dim`, `phi`, `alpha11`, `alpha22`,
//!   `alpha12`, `mass_ratio`, `size_ratio`, `x1`, `shear_rate`, `boltzmann`), `rheology`
//!   (`shear_rate`, then `mu`, `theta`, `pi`, `reduced_shear_rate`, `t1_t2`, `t_over_t` (per
//!   species), `p_over_nt`, `zeta_reduced`, `normal_stress_1`, `normal_stress_2`, `a2` (per
//!   species), `energy_balance`, each `{"mean", "stderr", "samples"}` or `null` where it does
//!   not apply), `error` (the message of a failed point, else `null`), `cost` (`candidates`,
//!   `collisions`, `majorant_raises`, `warm_up_seconds`, `measure_seconds`; `null` for theory)
//!   and `version`. Floats are written in shortest round-trip form, so they read back bit for
//!   bit; infinite or undefined values (the error of a single replica) are the strings `"inf"`,
//!   `"-inf"` and `"NaN"`. `pandas.read_json(path, lines=True)` reads the file.
//! - `STEM.csv`: the same, flat, one row per point with `NAME` and `NAME_err` columns
//!   ([`SweepRecord::csv_header`]). The JSON lines are the reference: on resume the CSV is
//!   rewritten from them.
//!
//! The order of the lines is the order the points finished. [`merge`] writes them sorted by
//! index.
//!
//! # Resuming
//!
//! Run the same sweep into the same files again and the points already in the JSON-lines file
//! are skipped; an interrupted last line (a killed job) is dropped and its point run again. A
//! [`StopFlag`] ([`SweepRunner::stop_flag`]) ends a sweep early: no new point starts, running
//! simulations stop at their next window boundary and are discarded (a partial measurement is
//! not a result), and the finished ones are kept. A point that failed (say, a run that is not
//! steady) is recorded with its error and not retried; delete its line to retry it.
//!
//! # The fingerprint
//!
//! [`Sweep::fingerprint`] hashes the whole description (points, methods with every setting,
//! seed) and is written in every record. Resuming into a file holding another fingerprint, or
//! merging files of different fingerprints, fails with [`Error::SweepMismatch`], so results of
//! different descriptions cannot mix. Changing any setting therefore starts a new sweep: write
//! it to a fresh folder. The hash also covers what a setting cannot show: the random stream of
//! ESMC's exact scheme (its scheme label), and whether freely cooling tasks (MD, or ESMC with
//! [`TemperatureControl::Free`], at zero shear) are estimated from windows scaled to one
//! temperature, as they are since the raw windows were found to bias the cooling rate.
//!
//! # Parallelism
//!
//! Points run in parallel on one rayon pool (the global one, or [`SweepRunner::threads`]
//! threads). ESMC runs its replicas on the same pool, so the two levels share the threads
//! instead of multiplying them: the machine is never oversubscribed, and a sweep of a few
//! many-replica points still uses every core. Results do not depend on the thread count.
//! Without the `rayon` feature points run one after another.
//!
//! # Sharding on a cluster
//!
//! [`SweepRunner::shard`]`(k, n)` runs only the tasks with `index % n == k`. Give every shard
//! its own files ([`SweepFiles::shard`]), then [`merge`] them. Method-major indices spread
//! each method's points evenly over the shards. Build once, then start the binary (concurrent
//! `cargo run`s would queue on the build lock). With SLURM, a job array of 8 tasks, each on
//! its cores:
//!
//! ```text
//! cargo build --release --example sweep
//! sbatch --array=0-7 --cpus-per-task=16 --wrap \
//!     'target/release/examples/sweep --shard $SLURM_ARRAY_TASK_ID/8 --threads $SLURM_CPUS_PER_TASK --out results'
//! # once every task has finished:
//! target/release/examples/sweep --out results --merge results/fig1-shard-*-of-8.jsonl
//! ```
//!
//! With GNU parallel, 4 shards on one 16-core host (give each shard its share of the cores,
//! or every shard starts a pool as large as the machine), or across hosts with
//! `--sshloginfile`:
//!
//! ```text
//! parallel -j 4 target/release/examples/sweep --shard {}/4 --threads 4 --out results ::: 0 1 2 3
//! target/release/examples/sweep --out results --merge results/fig1-shard-*-of-4.jsonl
//! ```
//!
//! A shard that was killed (time limit) resumes when it is submitted again.
//!
//! [`StopFlag`]: crate::run::StopFlag
//! [`Error::SweepMismatch`]: crate::error::Error::SweepMismatch
//! [`TemperatureControl::Free`]: crate::esmc::TemperatureControl::Free

mod fingerprint;
mod record;
mod runner;
mod spec;
mod storage;

pub use record::SweepRecord;
pub use runner::{RecordCallback, SweepRunner, SweepSummary, parse_shard};
pub use spec::{
    EsmcSettings, MdSettings, Method, MethodSettings, MethodSpec, RunSettings, StatePoint, Sweep,
    SweepTask,
};
pub use storage::{MergeSummary, SweepFiles, merge, read_records};

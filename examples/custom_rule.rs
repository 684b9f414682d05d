//! A user's own collision rule, observer, convergence loop and checkpoints, through the
//! public API only (features `proptest` and `serde`).
//!
//! The rule is a restitution that falls with the impact speed, e(g_n) = 1/(1 + g_n/g₀),
//! checked by the crate's published property checks. The observer counts the measured
//! collisions. The loop runs either route, held as a box of the user's own extension of
//! `Solver`, to the energy balance and then until the mean temperature is known to 2 %; then
//! it saves the solver, restores it, and checks that both measure the same next window.
//!
//! ```sh
//! cargo run --release --example custom_rule
//! ```

use granular_rheology::collision::normal_collision;
use granular_rheology::prelude::*;
use serde::{Deserialize, Serialize, de::DeserializeOwned};

/// e(g_n) = 1/(1 + g_n/g₀): nearly elastic for slow impacts.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct SoftImpacts {
    g0: f64,
}

impl EnskogCollision for SoftImpacts {
    fn collide<const D: usize>(
        &self,
        pair: &PairParams,
        v1: VecD<D>,
        v2: VecD<D>,
        n: VecD<D>,
        gn: f64,
    ) -> CollisionOutcome<D>
    where
        Dim<D>: Dimension,
    {
        normal_collision(pair, self.restitution(pair, gn), v1, v2, n, gn)
    }
    fn restitution(&self, _pair: &PairParams, gn: f64) -> f64 {
        1.0 / (1.0 + gn / self.g0)
    }
    fn is_elastic(&self, _pair: &PairParams) -> bool {
        false
    }
}

/// Counts the collisions of the measured windows.
#[derive(Default)]
struct Collisions(u64);

impl Observer<2> for Collisions {
    fn collision(&mut self, _record: &CollisionRecord<2>) {
        self.0 += 1;
    }
    fn wants_collisions(&self) -> bool {
        true
    }
}

/// A solver that can also save itself and come back from the bytes.
trait Checkpointed: Solver<2> {
    fn save(&self) -> Vec<u8>;
    fn restore(&self, bytes: &[u8]) -> Box<dyn Checkpointed>;
}

impl<T: Solver<2> + Serialize + DeserializeOwned + 'static> Checkpointed for T {
    fn save(&self) -> Vec<u8> {
        let mut bytes = Vec::new();
        ciborium::into_writer(self, &mut bytes).expect("a solver serialises");
        bytes
    }
    fn restore(&self, bytes: &[u8]) -> Box<dyn Checkpointed> {
        Box::new(ciborium::from_reader::<T, _>(bytes).expect("bytes of this solver"))
    }
}

const WINDOW: RunLength = RunLength::CollisionsPerParticle(20.0);

/// Warms up until a window's viscous heating balances its cooling to 2 % (Eq. (2)), then
/// measures until the standard error of the mean temperature is below `target` of it.
fn converge(solver: &mut dyn Solver<2>, target: f64) -> Result<(f64, f64, u64)> {
    for _ in 0..40 {
        let w = solver.measure_window(WINDOW, &mut ())?;
        if (-w.shear_rate * w.pressure.shear_stress() / w.cooling_power - 1.0).abs() < 0.02 {
            break;
        }
    }
    let (mut observer, mut temperatures) = (Collisions::default(), Vec::new());
    loop {
        temperatures.push(solver.measure_window(WINDOW, &mut observer)?.temperature());
        let n = temperatures.len() as f64;
        let mean = temperatures.iter().sum::<f64>() / n;
        let var = temperatures.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let error = (var / n).sqrt() / mean;
        if (n >= 4.0 && error < target) || n >= 40.0 {
            return Ok((mean, error, observer.0));
        }
    }
}

fn main() -> std::result::Result<(), Box<dyn std::error::Error>> {
    let rule = SoftImpacts { g0: 30.0 };
    // Momentum, the rule's own restitution, energy and impulse, exchange symmetry.
    granular_rheology::testing::check_rule::<_, 2>(&rule, 1000)?;
    // α = 1 in the mixture: the rule, not the table, decides the dissipation.
    let mix = DiscreteMixture::<2>::binary()
        .mass_ratio(2.0)
        .restitution(1.0)
        .packing_fraction(0.05)
        .build()?;
    let esmc = EsmcConfig {
        particles: 10_000,
        ..EsmcConfig::default()
    };
    let md = EdmdConfig {
        particles: 1000,
        temperature: 10.0,
        ..EdmdConfig::default()
    };
    let routes: Vec<(&str, Box<dyn Checkpointed>)> = vec![
        (
            "ESMC",
            Box::new(
                Esmc::builder(&mix)
                    .rule(rule.clone())
                    .config(esmc)
                    .build()?,
            ),
        ),
        (
            "MD",
            Box::new(Edmd::builder(&mix).rule(rule).config(md).build()?),
        ),
    ];
    for (name, mut solver) in routes {
        let (t, error, collisions) = converge(solver.as_mut(), 0.02)?;
        println!(
            "{name}: T = {t:.2} ± {:.1} %, {collisions} collisions observed",
            100.0 * error
        );
        let mut restored = solver.restore(&solver.save());
        let next = solver.measure_window(WINDOW, &mut ())?;
        assert_eq!(next, restored.measure_window(WINDOW, &mut ())?);
        println!("{name}: restored from its checkpoint, the next window is the same");
    }
    Ok(())
}

//! A user's own collision rule, observer and convergence loop, through the public API only.
//!
//! The rule is a restitution that falls with the impact speed, e(g_n) = 1/(1 + g_n/g₀),
//! checked by the crate's published property checks. The observer tallies the impact
//! speeds of the measured collisions. The loop measures windows of either route, held as a
//! `Box<dyn Solver<2>>`, until the error of the mean temperature falls below 2 %.
//!
//! ```sh
//! cargo run --release --example custom_rule
//! ```

use granular_rheology::collision::normal_collision;
use granular_rheology::prelude::*;

/// e(g_n) = 1/(1 + g_n/g₀): nearly elastic for slow impacts.
#[derive(Debug, Clone)]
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

/// Mean impact speed of the measured collisions.
#[derive(Default)]
struct ImpactSpeeds {
    sum: f64,
    count: u64,
}

impl<const D: usize> Observer<D> for ImpactSpeeds
where
    Dim<D>: Dimension,
{
    fn collision(&mut self, record: &CollisionRecord<D>) {
        self.sum += record.normal_speed;
        self.count += 1;
    }
    fn wants_collisions(&self) -> bool {
        true
    }
}

/// Warms up until a window's viscous heating balances its cooling to 2 % (Eq. (2)), then
/// measures windows until the standard error of the mean temperature is below `target` of
/// it (at most 40 windows each).
fn converge(solver: &mut dyn Solver<2>, target: f64) -> Result<(f64, f64, u64)> {
    let length = RunLength::CollisionsPerParticle(20.0);
    for _ in 0..40 {
        let w = solver.measure_window(length, &mut ())?;
        let heating = -w.shear_rate * w.pressure.shear_stress();
        if (heating / w.cooling_power - 1.0).abs() < 0.02 {
            break;
        }
    }
    let mut observer = ImpactSpeeds::default();
    let mut temperatures = Vec::new();
    loop {
        let window = solver.measure_window(length, &mut observer)?;
        temperatures.push(window.temperature());
        let n = temperatures.len() as f64;
        let mean = temperatures.iter().sum::<f64>() / n;
        let var = temperatures.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let error = (var / n).sqrt() / mean;
        if (temperatures.len() >= 4 && error < target) || temperatures.len() >= 40 {
            return Ok((mean, error, observer.count));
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
    let shear = UniformShear::new(1.0)?;
    let esmc_config = EsmcConfig {
        particles: 10_000,
        ..EsmcConfig::default()
    };
    let md_config = EdmdConfig {
        particles: 1000,
        temperature: 10.0,
        ..EdmdConfig::default()
    };
    let mut routes: Vec<(&str, Box<dyn Solver<2>>)> = vec![
        (
            "ESMC",
            Box::new(
                Esmc::builder(&mix)
                    .rule(rule.clone())
                    .shear(shear)
                    .config(esmc_config)
                    .build()?,
            ),
        ),
        (
            "MD",
            Box::new(
                Edmd::builder(&mix)
                    .rule(rule)
                    .shear(shear)
                    .config(md_config)
                    .build()?,
            ),
        ),
    ];
    for (name, solver) in &mut routes {
        let (t, error, collisions) = converge(solver.as_mut(), 0.02)?;
        println!(
            "{name}: T = {t:.3} ± {:.1} %, {collisions} collisions observed",
            100.0 * error
        );
    }
    Ok(())
}

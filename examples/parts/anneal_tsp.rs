//! Simulated annealing over permutations: a 30-city travelling salesman with the cities
//! on a circle, where the optimal tour is known (the perimeter polygon), solved with
//! 2-opt moves and Metropolis acceptance.

use mbrl::core::optim::{Control, Progress, Stop, minimize_with};
use mbrl::core::seed::rng_from_seed;
use mbrl::optim::{AnnealConfig, Cooling, SimulatedAnnealing};
use rand::{Rng, RngExt};

use crate::common::figure::{Series, line_chart};
use crate::common::{Args, Section};

const CITIES: usize = 30;
const STEPS: u64 = 20_000;

/// The instance: 30 cities at random angles on the unit circle (fixed seed 2024), and
/// the optimal tour length (the perimeter of their polygon, a sum of chords).
fn instance() -> (Vec<(f64, f64)>, f64) {
    let mut rng = rng_from_seed(2024);
    let mut angles: Vec<f64> = (0..CITIES)
        .map(|_| rng.random_range(0.0..std::f64::consts::TAU))
        .collect();
    let cities = angles.iter().map(|t| (t.cos(), t.sin())).collect();
    angles.sort_by(f64::total_cmp);
    let optimum = (0..CITIES)
        .map(|i| {
            let mut d = angles[(i + 1) % CITIES] - angles[i];
            if d < 0.0 {
                d += std::f64::consts::TAU;
            }
            2.0 * (d / 2.0).sin()
        })
        .sum();
    (cities, optimum)
}

fn tour_length(cities: &[(f64, f64)], tour: &[usize]) -> f64 {
    (0..tour.len())
        .map(|i| {
            let (a, b) = (cities[tour[i]], cities[tour[(i + 1) % tour.len()]]);
            (a.0 - b.0).hypot(a.1 - b.1)
        })
        .sum()
}

fn tour_points(cities: &[(f64, f64)], tour: &[usize]) -> Vec<(f64, f64)> {
    tour.iter()
        .chain(std::iter::once(&tour[0]))
        .map(|&c| cities[c])
        .collect()
}

/// The TSP section; `--seed` seeds the starting tour and the annealing.
pub fn run(args: &Args) -> Section {
    let mut s = Section::new(
        "anneal_tsp",
        "Simulated annealing: 30-city TSP on a circle (mbrl-optim)",
    );
    let (cities, optimum) = instance();
    let energy = |t: &Vec<usize>| tour_length(&cities, t);
    let mut rng = rng_from_seed(args.seed);
    let mut start: Vec<usize> = (0..CITIES).collect();
    for i in (1..CITIES).rev() {
        start.swap(i, rng.random_range(0..=i));
    }
    let initial = energy(&start);
    // 2-opt: reverse the stretch of the tour between two random positions.
    let two_opt = |t: &Vec<usize>, _temperature: f64, rng: &mut dyn Rng| {
        let mut next = t.clone();
        let (i, j) = (rng.random_range(0..CITIES), rng.random_range(0..CITIES));
        next[i.min(j)..=i.max(j)].reverse();
        next
    };
    let config = AnnealConfig {
        initial_temperature: 1.0,
        cooling: Cooling::Exponential { rate: 0.9995 },
        restart: None,
    };
    let mut sa = SimulatedAnnealing::with_fn(config, start.clone(), two_opt).expect("valid config");
    let mut trace = Vec::new();
    let mut observer = |p: &Progress| {
        if p.iteration.is_multiple_of(100) || p.iteration == 1 {
            trace.push((p.iteration as f64, p.best_cost));
        }
        Control::Continue
    };
    let report = minimize_with(
        &mut sa,
        &energy,
        &Stop::new().max_iterations(STEPS),
        &mut observer,
        &mut rng,
    )
    .expect("finite tour lengths");
    let stats = sa.stats();
    s.line(format!(
        "{CITIES} cities at random angles on the unit circle; 2-opt moves; T0 = 1, T_k = 0.9995^k; {STEPS} steps"
    ));
    s.metric(
        "initial_length",
        "initial tour length (random permutation)",
        initial,
        None,
    );
    s.metric(
        "final_length",
        "final tour length",
        report.cost,
        Some(&format!("optimum, the perimeter polygon: {optimum:.6}")),
    );
    s.metric(
        "relative_excess",
        "final / optimum - 1",
        report.cost / optimum - 1.0,
        Some("0 (the test requires < 1e-9 for 20 of 20 seeds)"),
    );
    s.line(format!(
        "accepted {} of {} moves; {} evaluations",
        stats.accepted, stats.steps, stats.evaluations
    ));
    s.value("optimum", optimum);
    s.value("accepted", stats.accepted);
    s.value("tour", report.solution.clone());

    let path = args.figure_path("anneal_tsp_cost.svg");
    line_chart(
        &path,
        "Annealing a 30-city tour: best length over steps",
        "step",
        "tour length",
        &[
            Series::line("best tour length", trace),
            Series::line("optimum", vec![(0.0, optimum), (STEPS as f64, optimum)]),
        ],
        None,
    )
    .expect("the figure is written");
    s.figure(path);
    let path = args.figure_path("anneal_tsp_tour.svg");
    line_chart(
        &path,
        "The tour before and after annealing",
        "x",
        "y",
        &[
            Series::line("random start", tour_points(&cities, &start)),
            Series::line("annealed", tour_points(&cities, &report.solution)),
            Series::points("cities", cities.clone()),
        ],
        None,
    )
    .expect("the figure is written");
    s.figure(path);
    s
}

//! Benchmarks of `mbrl-dyna`, on the task of the numpy peer
//! (`../shared/peers/python/dyna_bench.py`): Sutton & Barto's Dyna maze, Dyna-Q with
//! alpha = 0.1, gamma = 0.95, epsilon = 0.1, 30 runs x 50 episodes, n = 0, 5, 50. The
//! figures and the comparison are in `docs/BENCHMARKS.md` (section `mbrl-dyna`).
//!
//! ```text
//! cargo bench --bench dyna                                  # criterion only
//! MBRL_PEERS=1 cargo bench --bench dyna                     # then the numpy peer, same run
//! cargo bench --bench dyna -- --warm-up-time 1 --measurement-time 3
//! ```
//!
//! With `MBRL_PEERS=1` the bench runs the peer script after the criterion groups
//! (`MBRL_PEER_PYTHON`, default `~/.peers-venv/bin/python`; `MBRL_PEERS_DIR`, default
//! `../shared/peers/python` from the workspace root), times our experiment again right
//! after it, and prints both with the ratio.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group};
use mbrl::core::seed::{rng_from_seed, task_seeds};
use mbrl::dyna::experiment::run_episodes;
use mbrl::dyna::{DynaQ, DynaQConfig, DynaQPlus, DynaQPlusConfig, TabularAgent};
use mbrl::envs::GridMaze;

/// The peer's experiment: 30 runs x 50 episodes of Dyna-Q with `n` planning steps on the
/// Dyna maze; returns the total real steps and value updates (so nothing is optimised
/// away and the throughput is known).
fn maze_experiment(maze: &GridMaze, n: usize, seed: u64) -> (u64, u64) {
    let config = DynaQConfig {
        alpha: 0.1,
        gamma: 0.95,
        epsilon: 0.1,
        planning_steps: n,
    };
    let (mut steps, mut updates) = (0, 0);
    for s in task_seeds(&mut rng_from_seed(seed), 30) {
        let mut rng = rng_from_seed(s);
        let mut agent = DynaQ::for_mdp(config, maze).unwrap();
        run_episodes(&mut agent, maze, 50, usize::MAX, &mut rng).unwrap();
        steps += agent.counts().real_steps;
        updates += agent.counts().value_updates;
    }
    (steps, updates)
}

fn dyna_maze(c: &mut Criterion) {
    let maze = GridMaze::dyna_maze();
    let mut group = c.benchmark_group("dyna_maze_30x50");
    group.sample_size(20);
    for n in [0usize, 5, 50] {
        // The throughput is the value updates of one experiment (the same every
        // iteration: the seed is fixed), so criterion reports updates per second.
        let (_, updates) = maze_experiment(&maze, n, 0);
        group.throughput(Throughput::Elements(updates));
        group.bench_function(format!("dyna_q_n{n}"), |b| {
            b.iter(|| black_box(maze_experiment(&maze, n, 0)))
        });
    }
    group.finish();
}

/// Planning alone: 100,000 updates of an agent that has run 5 episodes of the maze.
fn planning_updates(c: &mut Criterion) {
    let maze = GridMaze::dyna_maze();
    let mut group = c.benchmark_group("planning_updates");
    const UPDATES: usize = 100_000;
    group.throughput(Throughput::Elements(UPDATES as u64));
    let mut rng = rng_from_seed(1);
    let mut dq = DynaQ::for_mdp(DynaQConfig::default(), &maze).unwrap();
    run_episodes(&mut dq, &maze, 5, usize::MAX, &mut rng).unwrap();
    group.bench_function("dyna_q", |b| {
        b.iter(|| black_box(dq.plan(UPDATES, &mut rng)))
    });
    let mut plus = DynaQPlus::for_mdp(DynaQPlusConfig::default(), &maze).unwrap();
    run_episodes(&mut plus, &maze, 5, usize::MAX, &mut rng).unwrap();
    group.bench_function("dyna_q_plus", |b| {
        b.iter(|| black_box(plus.plan(UPDATES, &mut rng)))
    });
    group.finish();
}

criterion_group!(benches, dyna_maze, planning_updates);

/// The peer's n = 50 time, from its JSON line `{"bench": "dyna_q_maze", "params":
/// {"planning_steps": 50, ...}, "seconds": ...}`.
fn peer_seconds(output: &str, n: usize) -> Option<f64> {
    output.lines().find_map(|line| {
        let v: serde_json::Value = serde_json::from_str(line).ok()?;
        (v["bench"] == "dyna_q_maze" && v["params"]["planning_steps"] == n)
            .then(|| v["seconds"].as_f64())
            .flatten()
    })
}

/// Runs the numpy peer, then times our experiment (best of 10), and prints the ratios.
fn side_by_side() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::var("MBRL_PEERS_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|_| root.join("../shared/peers/python"));
    let python = std::env::var("MBRL_PEER_PYTHON").unwrap_or_else(|_| {
        format!(
            "{}/.peers-venv/bin/python",
            std::env::var("HOME").unwrap_or_default()
        )
    });
    println!(
        "\nside by side: {python} {}",
        dir.join("dyna_bench.py").display()
    );
    let out = match std::process::Command::new(&python)
        .arg("dyna_bench.py")
        .current_dir(&dir)
        .output()
    {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).into_owned(),
        Ok(o) => {
            println!("the peer failed: {}", String::from_utf8_lossy(&o.stderr));
            return;
        }
        Err(e) => {
            println!("cannot run the peer: {e}");
            return;
        }
    };
    let maze = GridMaze::dyna_maze();
    for n in [0usize, 5, 50] {
        let Some(peer) = peer_seconds(&out, n) else {
            println!("n = {n}: no peer figure in its output");
            continue;
        };
        let mut best = Duration::MAX;
        let mut updates = 0;
        for _ in 0..10 {
            let t = Instant::now();
            let (_, u) = black_box(maze_experiment(&maze, n, 0));
            best = best.min(t.elapsed());
            updates = u;
        }
        let ours = best.as_secs_f64();
        println!(
            "dyna maze 30 runs x 50 episodes, n = {n}: numpy peer {peer:.3} s, mbrl {:.2} ms \
             (best of 10; {:.1} M value updates/s): {:.0} x faster",
            ours * 1e3,
            updates as f64 / ours / 1e6,
            peer / ours
        );
    }
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    if std::env::var("MBRL_PEERS").is_ok_and(|v| v == "1") {
        side_by_side();
    }
}

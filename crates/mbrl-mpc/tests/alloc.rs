//! No heap allocation per plan after warm-up, shown with a counting global allocator.
//!
//! The allocator counts the allocations of the test's thread and of its rayon pool's
//! workers (an atomic counter, so that the workers are counted too under the `parallel`
//! feature), not those of the test harness's own threads; this file holds a single test
//! so that no other test runs beside it. The unsafe code is the
//! `GlobalAlloc` impl this measurement needs.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use mbrl_core::control::{Bounds, Dynamics, QuadraticCost, SampledDynamics};
use mbrl_core::optim::AskTell;
use mbrl_core::seed::rng_from_seed;
use mbrl_envs::{DoubleIntegrator, Pendulum};
use mbrl_mpc::rollout::{Evaluator, TrajectorySampling};
use mbrl_mpc::{
    Mpc, MpcConfig, Mppi, MppiConfig, ParticleConfig, RandomShooting, RandomShootingConfig,
    ShootingCem, ShootingCemConfig,
};
use mbrl_optim::{Cem, CemConfig};
use rand::Rng;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// Whether this thread's allocations count: the test's thread and the workers of its
    /// rayon pool (marked by the pool's start handler), not the test harness's own
    /// threads, whose first blocking wait allocates at a moment of their choosing.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

/// Counts the calling thread's allocations from now on.
fn count_this_thread() {
    COUNTED.with(|c| c.set(true));
}

struct Counting;

// SAFETY: forwards to the system allocator; it reads a thread-local `Cell` with a const
// initialiser (no allocation, no destructor) and bumps an atomic counter.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTED.try_with(Cell::get).unwrap_or(false) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTED.try_with(Cell::get).unwrap_or(false) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by 20 closed-loop steps after 2 warm-up steps.
fn allocations_per_plan<E: Evaluator, O: AskTell, P: Dynamics>(
    mut mpc: Mpc<E, O>,
    plant: &P,
    x0: [f64; 2],
) -> u64 {
    let mut rng = rng_from_seed(0);
    let (mut x, mut next, mut u) = (x0, [0.0; 2], [0.0]);
    let mut step = |mpc: &mut Mpc<E, O>, x: &mut [f64; 2]| {
        mpc.act_into(x, &mut u, &mut rng).unwrap();
        plant.step(x, &u, &mut next);
        *x = next;
    };
    for _ in 0..2 {
        step(&mut mpc, &mut x);
    }
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 0..20 {
        step(&mut mpc, &mut x);
    }
    assert_eq!(mpc.plans(), 22);
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

/// The pendulum with an ensemble of 3 members (member k scales gravity by 1 + 0.05 k)
/// and process noise, for the particle path.
#[derive(Debug, Clone)]
struct Ensemble(Vec<Pendulum>);
impl Dynamics for Ensemble {
    fn state_dim(&self) -> usize {
        2
    }
    fn action_dim(&self) -> usize {
        1
    }
    fn step(&self, x: &[f64], u: &[f64], next: &mut [f64]) {
        self.0[0].step(x, u, next);
    }
    fn action_bounds(&self) -> Option<&Bounds> {
        self.0[0].action_bounds()
    }
}
impl SampledDynamics for Ensemble {
    fn n_members(&self) -> usize {
        self.0.len()
    }
    fn sample_step<R: Rng + ?Sized>(
        &self,
        member: usize,
        x: &[f64],
        u: &[f64],
        next: &mut [f64],
        rng: &mut R,
    ) {
        self.0[member].sample_step(0, x, u, next, rng);
    }
}

#[test]
fn planning_allocates_nothing_after_warm_up() {
    count_this_thread();
    // With `parallel`, plan from inside a rayon pool: a parallel call made from outside
    // one goes through rayon's global job injector, which allocates a block of slots
    // every 63 calls (crossbeam's `Injector`); inside the pool the jobs go to the
    // workers' own deques, which do not allocate once grown. A worker allocates its deque
    // and its epoch handle when its thread starts: the broadcast waits until every
    // worker has started (under load a thread can start late, during the count). The
    // planning helpers are held (`team::with_helpers`): recruiting one allocates its
    // rayon job, which happens on the first plan and again only after a helper went
    // back to rayon, `team::LINGER` after the last loop, which a descheduled planning
    // thread could otherwise cause in the middle of the count.
    #[cfg(feature = "parallel")]
    {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .start_handler(|_| count_this_thread())
            .build()
            .unwrap();
        pool.broadcast(|_| ());
        pool.install(|| mbrl_mpc::team::with_helpers(check_every_planner));
    }
    #[cfg(not(feature = "parallel"))]
    check_every_planner();
}

fn check_every_planner() {
    let h = 20;
    let di = DoubleIntegrator::new(0.1)
        .unwrap()
        .with_action_bounds(-1.0, 1.0)
        .unwrap();
    let cost = QuadraticCost::diagonal(&[1.0, 1.0], &[0.01]).unwrap();
    let config = MpcConfig {
        horizon: h,
        ..MpcConfig::default()
    };
    let x0 = [5.0, 0.0];
    let mut counts = Vec::new();
    let cem = ShootingCem::new(h, ShootingCemConfig::default()).unwrap();
    let mpc = Mpc::new(di.clone(), cost.clone(), cem, config.clone()).unwrap();
    counts.push(("ShootingCem", allocations_per_plan(mpc, &di, x0)));
    let cem = Cem::isotropic(CemConfig::plain(500, 50), &vec![0.0; h], 1.0).unwrap();
    let mpc = Mpc::new(di.clone(), cost.clone(), cem, config.clone()).unwrap();
    counts.push(("mbrl-optim Cem", allocations_per_plan(mpc, &di, x0)));
    let mppi = Mppi::new(h, 1, MppiConfig::default()).unwrap();
    let mpc = Mpc::new(di.clone(), cost.clone(), mppi, config.clone()).unwrap();
    counts.push(("Mppi", allocations_per_plan(mpc, &di, x0)));
    let full = MppiConfig {
        covariance: Some(vec![0.25]),
        ..MppiConfig::default()
    };
    let mppi = Mppi::new(h, 1, full).unwrap();
    let own = MpcConfig {
        spread: mbrl_mpc::Spread::Optimizer,
        ..config.clone()
    };
    let mpc = Mpc::new(di.clone(), cost.clone(), mppi, own).unwrap();
    counts.push(("Mppi, full covariance", allocations_per_plan(mpc, &di, x0)));
    let rs = RandomShooting::new(h, RandomShootingConfig::default()).unwrap();
    let mpc = Mpc::new(di.clone(), cost.clone(), rs, config.clone()).unwrap();
    counts.push(("RandomShooting", allocations_per_plan(mpc, &di, x0)));
    let p = Pendulum::new();
    let noisy = mbrl_envs::PendulumConfig {
        noise_std: 0.01,
        ..Default::default()
    };
    let members: Vec<Pendulum> = (0..3)
        .map(|k| {
            mbrl_envs::PendulumConfig {
                gravity: 10.0 * (1.0 + 0.05 * k as f64),
                ..noisy
            }
            .build()
            .unwrap()
        })
        .collect();
    for sampling in [TrajectorySampling::Infinity, TrajectorySampling::PerStep] {
        let particles = ParticleConfig {
            particles: 5,
            sampling,
            risk: 0.5,
        };
        let cem = ShootingCem::new(h, ShootingCemConfig::default()).unwrap();
        let mpc = Mpc::with_particles(
            Ensemble(members.clone()),
            p.clone(),
            cem,
            config.clone(),
            particles,
        )
        .unwrap();
        counts.push((
            "particles",
            allocations_per_plan(mpc, &p, Pendulum::hanging_down()),
        ));
    }
    for (name, n) in &counts {
        assert_eq!(*n, 0, "{name}: {n} allocations in 20 plans");
    }
}

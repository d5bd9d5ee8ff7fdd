//! Running agents on environments and recording what they learn.
//!
//! - [`run_episodes`]: episodes of a fixed [`FiniteMdp`] from its initial state, as in
//!   the Dyna maze experiment (Sutton & Barto 2018, Figure 8.2): the steps per episode.
//! - [`run_steps`]: a fixed number of real steps on a world that may change with the step
//!   count, episodes restarting at the initial state, as in the blocking and shortcut
//!   mazes (Figures 8.4 and 8.5): the cumulative reward per step.
//! - [`greedy_path_len`]: the length of the greedy path from the initial state, the
//!   check of "has the agent found a (near) shortest path" (Example 8.4).
//!
//! Both runners fill a [`LearningCurve`] and check once that the agent's table fits the
//! environment, then check every state the environment produces (an out-of-range state
//! is an error, not a panic).
//!
//! ```
//! use mbrl_core::seed::rng_from_seed;
//! use mbrl_dyna::{DynaQ, DynaQConfig, experiment};
//! use mbrl_envs::Chain;
//!
//! let chain = Chain::new();
//! let mut agent = DynaQ::for_mdp(DynaQConfig::default(), &chain).unwrap();
//! let mut rng = rng_from_seed(1);
//! // 200 real steps on a world that never changes.
//! let curve = experiment::run_steps(&mut agent, |_| &chain, 200, &mut rng).unwrap();
//! assert_eq!(curve.cumulative_reward.len(), 200);
//! // One reward per finished episode.
//! assert_eq!(curve.total_reward(), curve.steps_per_episode.len() as f64);
//! let len = experiment::greedy_path_len(agent.q(), &chain, 10, &mut rng).unwrap();
//! assert_eq!(len, Some(2));
//! ```

use mbrl_core::error::{Error, Result, check_dim};
use mbrl_core::mdp::FiniteMdp;
use rand::Rng;

use crate::agent::TabularAgent;
use crate::table::QTable;

/// What a run recorded.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LearningCurve {
    /// The number of real steps of every finished episode (an episode cut short by the
    /// step cap counts as finished at the cap).
    pub steps_per_episode: Vec<usize>,
    /// The total reward of every finished episode.
    pub reward_per_episode: Vec<f64>,
    /// The cumulative reward after each real step of the run.
    pub cumulative_reward: Vec<f64>,
    /// The agent's value-update count at the end of every finished episode.
    pub value_updates: Vec<u64>,
}

impl LearningCurve {
    /// The reward collected over the run.
    pub fn total_reward(&self) -> f64 {
        self.cumulative_reward.last().copied().unwrap_or(0.0)
    }

    /// The number of real steps of the run.
    pub fn real_steps(&self) -> usize {
        self.cumulative_reward.len()
    }
}

/// `Err` unless the agent's table is sized for `mdp`.
fn check_sizes<A: TabularAgent + ?Sized, M: FiniteMdp + ?Sized>(agent: &A, mdp: &M) -> Result<()> {
    check_dim("mdp.n_states", agent.q().n_states(), mdp.n_states())?;
    check_dim("mdp.n_actions", agent.q().n_actions(), mdp.n_actions())
}

/// `Err` naming the state if the environment produced one out of range.
#[inline]
fn check_env_state(state: usize, n_states: usize) -> Result<()> {
    if state < n_states {
        Ok(())
    } else {
        bad_env_state(state, n_states)
    }
}

#[cold]
#[inline(never)]
fn bad_env_state(state: usize, n_states: usize) -> Result<()> {
    Err(Error::invalid(
        "state",
        state,
        format!("the environment produced a state >= n_states = {n_states}"),
    ))
}

/// Runs `episodes` episodes of `agent` on `mdp`, each from `mdp.initial_state` until a
/// terminal state or `max_steps` real steps, the agent learning (and planning) after
/// every step.
///
/// # Errors
/// `max_steps = 0`; an agent sized for another MDP; a state out of range or a
/// non-finite reward from the environment.
pub fn run_episodes<A, M, R>(
    agent: &mut A,
    mdp: &M,
    episodes: usize,
    max_steps: usize,
    rng: &mut R,
) -> Result<LearningCurve>
where
    A: TabularAgent + ?Sized,
    M: FiniteMdp + ?Sized,
    R: Rng + ?Sized,
{
    mbrl_core::error::check_at_least("max_steps", max_steps, 1)?;
    check_sizes(agent, mdp)?;
    let mut curve = LearningCurve {
        steps_per_episode: Vec::with_capacity(episodes),
        reward_per_episode: Vec::with_capacity(episodes),
        value_updates: Vec::with_capacity(episodes),
        cumulative_reward: Vec::new(),
    };
    let mut total = 0.0;
    for _ in 0..episodes {
        let mut state = mdp.initial_state(rng);
        check_env_state(state, mdp.n_states())?;
        let (mut steps, mut reward) = (0, 0.0);
        while steps < max_steps && !mdp.is_terminal(&state) {
            let action = agent.choose(state, rng);
            let step = mdp.step(&state, &action, rng);
            agent.learn(state, action, &step, rng)?;
            steps += 1;
            reward += step.reward;
            total += step.reward;
            curve.cumulative_reward.push(total);
            if step.terminal {
                break;
            }
            state = step.next;
        }
        curve.steps_per_episode.push(steps);
        curve.reward_per_episode.push(reward);
        curve.value_updates.push(agent.counts().value_updates);
    }
    Ok(curve)
}

/// Runs `agent` for `steps` real steps on a world that may change: real step `t`
/// (counted from 0 in this run) is taken in `world(t)`. An episode ends at a terminal
/// state and the next starts at the initial state of the world in force; the agent
/// keeps its table and model across the change. For a world that never changes pass
/// `|_| &mdp`; for Sutton & Barto's blocking maze, `|t| blocking.maze_at(t)`.
///
/// # Errors
/// An agent sized for another MDP (checked at every change of world); a state out of
/// range or a non-finite reward from the environment.
pub fn run_steps<'w, A, M, F, R>(
    agent: &mut A,
    world: F,
    steps: usize,
    rng: &mut R,
) -> Result<LearningCurve>
where
    A: TabularAgent + ?Sized,
    M: FiniteMdp + ?Sized + 'w,
    F: Fn(u64) -> &'w M,
    R: Rng + ?Sized,
{
    let mut curve = LearningCurve {
        cumulative_reward: Vec::with_capacity(steps),
        ..LearningCurve::default()
    };
    let mut mdp = world(0);
    check_sizes(agent, mdp)?;
    let mut state = mdp.initial_state(rng);
    check_env_state(state, mdp.n_states())?;
    let (mut total, mut ep_steps, mut ep_reward) = (0.0, 0usize, 0.0);
    for t in 0..steps as u64 {
        let now = world(t);
        if !std::ptr::addr_eq(now, mdp) {
            check_sizes(agent, now)?;
            mdp = now;
        }
        if mdp.is_terminal(&state) {
            // Only possible if the world changed under the agent's feet onto a terminal.
            state = mdp.initial_state(rng);
            check_env_state(state, mdp.n_states())?;
        }
        let action = agent.choose(state, rng);
        let step = mdp.step(&state, &action, rng);
        agent.learn(state, action, &step, rng)?;
        total += step.reward;
        ep_steps += 1;
        ep_reward += step.reward;
        curve.cumulative_reward.push(total);
        if step.terminal {
            curve.steps_per_episode.push(ep_steps);
            curve.reward_per_episode.push(ep_reward);
            curve.value_updates.push(agent.counts().value_updates);
            (ep_steps, ep_reward) = (0, 0.0);
            state = mdp.initial_state(rng);
            check_env_state(state, mdp.n_states())?;
        } else {
            state = step.next;
        }
    }
    Ok(curve)
}

/// The length of the greedy path from `mdp.initial_state`: the agent follows
/// [`QTable::argmax`] (the lowest action among ties, so the check itself explores
/// nothing) and the result is the number of steps to a terminal state, or `None` if
/// none is reached within `max_steps`. On a deterministic world the path is a function
/// of the table; on a stochastic one it is one sampled path.
///
/// # Errors
/// A table sized for another MDP, or a state out of range from the environment.
pub fn greedy_path_len<M, R>(
    q: &QTable,
    mdp: &M,
    max_steps: usize,
    rng: &mut R,
) -> Result<Option<usize>>
where
    M: FiniteMdp + ?Sized,
    R: Rng + ?Sized,
{
    check_dim("mdp.n_states", q.n_states(), mdp.n_states())?;
    check_dim("mdp.n_actions", q.n_actions(), mdp.n_actions())?;
    let mut state = mdp.initial_state(rng);
    check_env_state(state, mdp.n_states())?;
    for steps in 0..max_steps {
        if mdp.is_terminal(&state) {
            return Ok(Some(steps));
        }
        let step = mdp.step(&state, &q.argmax(state), rng);
        check_env_state(step.next, mdp.n_states())?;
        if step.terminal {
            return Ok(Some(steps + 1));
        }
        state = step.next;
    }
    Ok(mdp.is_terminal(&state).then_some(max_steps))
}

/// The greedy path itself (the states visited, the initial one first), for drawing;
/// stops at a terminal state or after `max_steps` steps.
///
/// # Errors
/// As [`greedy_path_len`].
pub fn greedy_path<M, R>(q: &QTable, mdp: &M, max_steps: usize, rng: &mut R) -> Result<Vec<usize>>
where
    M: FiniteMdp + ?Sized,
    R: Rng + ?Sized,
{
    check_dim("mdp.n_states", q.n_states(), mdp.n_states())?;
    check_dim("mdp.n_actions", q.n_actions(), mdp.n_actions())?;
    let mut state = mdp.initial_state(rng);
    check_env_state(state, mdp.n_states())?;
    let mut path = vec![state];
    for _ in 0..max_steps {
        if mdp.is_terminal(&state) {
            break;
        }
        let step = mdp.step(&state, &q.argmax(state), rng);
        check_env_state(step.next, mdp.n_states())?;
        path.push(step.next);
        if step.terminal {
            break;
        }
        state = step.next;
    }
    Ok(path)
}

/// The elementwise mean of several curves of equal length (learning curves averaged over
/// runs). Shorter curves end the average where they end: entry `i` averages the curves
/// that have one.
pub fn mean_curve<'a, I>(curves: I) -> Vec<f64>
where
    I: IntoIterator<Item = &'a [f64]>,
{
    let mut sum: Vec<f64> = Vec::new();
    let mut count: Vec<usize> = Vec::new();
    for c in curves {
        if c.len() > sum.len() {
            sum.resize(c.len(), 0.0);
            count.resize(c.len(), 0);
        }
        for (i, v) in c.iter().enumerate() {
            sum[i] += v;
            count[i] += 1;
        }
    }
    sum.iter().zip(&count).map(|(s, &n)| s / n as f64).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DynaQ, DynaQConfig};
    use mbrl_core::mdp::{Mdp, Step};

    /// A broken world: from state 0 every action leads to state 9 of 2.
    struct Broken;
    impl Mdp for Broken {
        type State = usize;
        type Action = usize;
        fn initial_state<R: Rng + ?Sized>(&self, _: &mut R) -> usize {
            0
        }
        fn step<R: Rng + ?Sized>(&self, _: &usize, _: &usize, _: &mut R) -> Step<usize> {
            Step {
                next: 9,
                reward: 0.0,
                terminal: false,
            }
        }
    }
    impl FiniteMdp for Broken {
        fn n_states(&self) -> usize {
            2
        }
        fn n_actions(&self) -> usize {
            1
        }
    }

    #[test]
    fn a_broken_environment_or_a_mismatched_agent_is_an_error() {
        let mut rng = mbrl_core::seed::rng_from_seed(0);
        let mut agent = DynaQ::new(DynaQConfig::default(), 2, 1).unwrap();
        let e = run_episodes(&mut agent, &Broken, 1, 10, &mut rng).unwrap_err();
        assert!(e.to_string().contains("`step.next` = 9"), "{e}");
        let mut other = DynaQ::new(DynaQConfig::default(), 3, 1).unwrap();
        let e = run_steps(&mut other, |_| &Broken, 10, &mut rng).unwrap_err();
        assert!(e.to_string().contains("mdp.n_states"), "{e}");
        let e = run_episodes(&mut agent, &Broken, 1, 0, &mut rng).unwrap_err();
        assert!(e.to_string().contains("`max_steps` = 0"), "{e}");
        let e = greedy_path_len(agent.q(), &Broken, 5, &mut rng).unwrap_err();
        assert!(e.to_string().contains("`state` = 9"), "{e}");
    }

    #[test]
    fn mean_curve_averages_where_curves_exist() {
        let a = [1.0, 2.0, 3.0];
        let b = [3.0, 4.0];
        assert_eq!(mean_curve([&a[..], &b[..]]), vec![2.0, 3.0, 3.0]);
    }
}

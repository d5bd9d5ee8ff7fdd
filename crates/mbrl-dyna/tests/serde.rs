//! Q tables, models, queues, agents and curves round-trip through serde (JSON).
#![cfg(feature = "serde")]

use mbrl_core::seed::rng_from_seed;
use mbrl_dyna::experiment::{LearningCurve, run_episodes};
use mbrl_dyna::{
    DynaQ, DynaQConfig, DynaQPlus, DynaQPlusConfig, PrioritizedSweeping, PrioritizedSweepingConfig,
    QTable, SampleModel, TabularAgent,
};
use mbrl_envs::{Chain, GridMaze};

fn round_trip<T: serde::Serialize + serde::de::DeserializeOwned>(value: &T) -> T {
    serde_json::from_str(&serde_json::to_string(value).unwrap()).unwrap()
}

#[test]
fn trained_agents_round_trip_and_continue_identically() {
    let maze = GridMaze::dyna_maze();
    let mut rng = rng_from_seed(1);
    let mut agent = DynaQ::for_mdp(DynaQConfig::default(), &maze).unwrap();
    let curve: LearningCurve = run_episodes(&mut agent, &maze, 5, 100_000, &mut rng).unwrap();
    assert_eq!(round_trip(&curve), curve);
    let q: QTable = round_trip(agent.q());
    assert_eq!(&q, agent.q());
    let mut copy: DynaQ = round_trip(&agent);
    assert_eq!(copy, agent);
    // The copy and the original learn the same from the same draws.
    let (mut r1, mut r2) = (rng_from_seed(9), rng_from_seed(9));
    run_episodes(&mut agent, &maze, 3, 100_000, &mut r1).unwrap();
    run_episodes(&mut copy, &maze, 3, 100_000, &mut r2).unwrap();
    assert_eq!(copy.q(), agent.q());

    let mut plus = DynaQPlus::for_mdp(DynaQPlusConfig::default(), &maze).unwrap();
    run_episodes(&mut plus, &maze, 3, 100_000, &mut rng).unwrap();
    assert_eq!(round_trip(&plus), plus);

    let mut ps = PrioritizedSweeping::for_mdp(PrioritizedSweepingConfig::default(), &maze).unwrap();
    run_episodes(&mut ps, &maze, 3, 100_000, &mut rng).unwrap();
    let ps2: PrioritizedSweeping = round_trip(&ps);
    assert_eq!(ps2, ps);
    assert_eq!(ps2.queue(), ps.queue());

    let chain = Chain::new().with_slip(0.2).unwrap();
    let model = SampleModel::new(3, 2).unwrap();
    let mut sq = DynaQ::with_model(DynaQConfig::default(), model).unwrap();
    run_episodes(&mut sq, &chain, 20, 10_000, &mut rng).unwrap();
    let sq2: DynaQ<SampleModel> = round_trip(&sq);
    assert_eq!(sq2.model(), sq.model());
    assert_eq!(sq2.counts(), TabularAgent::counts(&sq));
    assert_eq!(
        round_trip(&DynaQPlusConfig::default()),
        DynaQPlusConfig::default()
    );
}

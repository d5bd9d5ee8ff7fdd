//! Monte Carlo tree search for mbrl: UCT and PUCT (AlphaZero style) for games and MDPs. (in progress)

//! Dyna for mbrl: Dyna-Q, Dyna-Q+ and prioritized sweeping on tabular MDPs. (in progress)

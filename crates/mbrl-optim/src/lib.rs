//! Optimizers for mbrl: stochastic gradient descent, the cross-entropy method, simulated annealing, a genetic algorithm and CMA-ES. (in progress)

//! Models with uncertainty for mbrl: Gaussian processes, Bayesian linear regression, bootstrapped ensembles. (in progress)

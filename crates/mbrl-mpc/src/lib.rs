//! Model predictive control for mbrl: receding-horizon shooting with any optimizer, MPPI, and LQR. (in progress)

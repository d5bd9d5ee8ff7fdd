//! The double integrator: reference steps, exactness of the zero-order hold, bounds,
//! batches, and errors.

use mbrl_core::control::{Cost, Dynamics};
use mbrl_envs::{Discretization, DoubleIntegrator};

#[test]
fn one_step_from_1_0_with_u_1_and_dt_0_1() {
    let mut next = [0.0; 2];
    DoubleIntegrator::new(0.1)
        .unwrap()
        .step(&[1.0, 0.0], &[1.0], &mut next);
    approx::assert_abs_diff_eq!(next[0], 1.005, epsilon = 1e-15);
    approx::assert_abs_diff_eq!(next[1], 0.1, epsilon = 1e-15);
    DoubleIntegrator::euler(0.1)
        .unwrap()
        .step(&[1.0, 0.0], &[1.0], &mut next);
    assert_eq!(next, [1.0, 0.1]);
}

#[test]
fn zero_order_hold_is_exact_for_piecewise_constant_actions_and_euler_is_not() {
    // Under constant u for time T: p(T) = p0 + v0 T + u T^2 / 2, v(T) = v0 + u T.
    let (dt, n, u) = (0.05, 40, -0.7);
    let (p0, v0) = (0.3, 1.1);
    let t = dt * n as f64;
    let exact = [p0 + v0 * t + 0.5 * u * t * t, v0 + u * t];
    let run = |sys: &DoubleIntegrator| {
        let mut x = [p0, v0];
        let mut next = [0.0; 2];
        for _ in 0..n {
            sys.step(&x, &[u], &mut next);
            x = next;
        }
        x
    };
    let zoh = run(&DoubleIntegrator::new(dt).unwrap());
    approx::assert_abs_diff_eq!(zoh[0], exact[0], epsilon = 1e-12);
    approx::assert_abs_diff_eq!(zoh[1], exact[1], epsilon = 1e-12);
    // Euler misses u dt^2 / 2 per step, u T dt / 2 in total.
    let euler = run(&DoubleIntegrator::euler(dt).unwrap());
    approx::assert_abs_diff_eq!(exact[0] - euler[0], 0.5 * u * t * dt, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(euler[1], exact[1], epsilon = 1e-12);
}

#[test]
fn bounds_clip_the_action_and_are_reported() {
    let sys = DoubleIntegrator::new(0.1)
        .unwrap()
        .with_action_bounds(-1.0, 1.0)
        .unwrap();
    let b = sys.action_bounds().unwrap();
    assert_eq!((b.lower(), b.upper()), (&[-1.0][..], &[1.0][..]));
    let (mut clipped, mut at_bound) = ([0.0; 2], [0.0; 2]);
    sys.step(&[0.0, 0.0], &[5.0], &mut clipped);
    sys.step(&[0.0, 0.0], &[1.0], &mut at_bound);
    assert_eq!(clipped, at_bound);
    assert!(
        DoubleIntegrator::new(0.1)
            .unwrap()
            .action_bounds()
            .is_none()
    );
}

#[test]
fn batch_step_matches_single_steps() {
    for sys in [
        DoubleIntegrator::new(0.2).unwrap(),
        DoubleIntegrator::new(0.2)
            .unwrap()
            .with_discretization(Discretization::Euler)
            .with_action_bounds(-0.5, 0.25)
            .unwrap(),
    ] {
        let states = [1.0, 0.0, -2.0, 0.5, 0.0, 3.0];
        let actions = [1.0, -1.0, 0.1];
        let mut batch = [0.0; 6];
        sys.step_batch(&states, &actions, &mut batch);
        for i in 0..3 {
            let mut one = [0.0; 2];
            sys.step(&states[2 * i..2 * i + 2], &actions[i..i + 1], &mut one);
            assert_eq!(&batch[2 * i..2 * i + 2], &one);
        }
    }
}

#[test]
fn riccati_iteration_on_a_and_b_gives_a_stabilising_gain() {
    // P <- Q + A'PA - A'PB (R + B'PB)^-1 B'PA, K = (R + B'PB)^-1 B'PA; simulated with
    // `step`, the closed loop u = -Kx must drive the state to 0, and the summed stage
    // cost from x0 must equal x0' P x0 (A, B and the cost agree with the simulator).
    let sys = DoubleIntegrator::new(0.1).unwrap();
    let (a, b) = (sys.a_matrix(), sys.b_matrix());
    let (q, r) = (sys.cost().q().to_vec(), sys.cost().r()[0]);
    let mut p = q.clone();
    let mut k = [0.0; 2];
    for _ in 0..10_000 {
        // PA, PB
        let pa = [
            p[0] * a[0] + p[1] * a[2],
            p[0] * a[1] + p[1] * a[3],
            p[2] * a[0] + p[3] * a[2],
            p[2] * a[1] + p[3] * a[3],
        ];
        let pb = [p[0] * b[0] + p[1] * b[1], p[2] * b[0] + p[3] * b[1]];
        let s = r + b[0] * pb[0] + b[1] * pb[1];
        let bpa = [b[0] * pa[0] + b[1] * pa[2], b[0] * pa[1] + b[1] * pa[3]];
        k = [bpa[0] / s, bpa[1] / s];
        let apa = [
            a[0] * pa[0] + a[2] * pa[2],
            a[0] * pa[1] + a[2] * pa[3],
            a[1] * pa[0] + a[3] * pa[2],
            a[1] * pa[1] + a[3] * pa[3],
        ];
        p = vec![
            q[0] + apa[0] - bpa[0] * k[0],
            q[1] + apa[1] - bpa[0] * k[1],
            q[2] + apa[2] - bpa[1] * k[0],
            q[3] + apa[3] - bpa[1] * k[1],
        ];
    }
    let x0 = [1.0, 0.0];
    let mut x = x0;
    let mut total = 0.0;
    let mut next = [0.0; 2];
    for _ in 0..2000 {
        let u = -(k[0] * x[0] + k[1] * x[1]);
        total += sys.stage_cost(&x, &[u]);
        sys.step(&x, &[u], &mut next);
        x = next;
    }
    assert!(x[0].abs() < 1e-9 && x[1].abs() < 1e-9, "{x:?}");
    let value = x0[0] * (p[0] * x0[0] + p[1] * x0[1]) + x0[1] * (p[2] * x0[0] + p[3] * x0[1]);
    approx::assert_relative_eq!(total, value, max_relative = 1e-9);
}

#[test]
fn bad_parameters_are_errors_naming_them() {
    for dt in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let e = DoubleIntegrator::new(dt).unwrap_err();
        assert!(e.to_string().contains("`dt`"), "{e}");
        assert!(DoubleIntegrator::euler(dt).is_err());
    }
    let e = DoubleIntegrator::new(0.1)
        .unwrap()
        .with_action_bounds(2.0, 1.0)
        .unwrap_err();
    assert!(e.to_string().contains("`lower` = 2"), "{e}");
    assert!(e.to_string().contains("above upper bound 1"), "{e}");
}

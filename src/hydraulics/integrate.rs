//! Fixed-step integration schemes shared by the hydraulic task and the bench.
//! Both are deterministic: the same inputs give the same bits.

/// The fixed-step scheme used for the hydraulic state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Forward Euler (eq. 2.27), the thesis' PLC method.
    Euler,
    /// Classic fourth-order Runge–Kutta (default): same step, far smaller error.
    #[default]
    Rk4,
}

impl Integrator {
    /// Weights of the stage rates in the step's mean (Euler: one stage, RK4: four).
    pub fn stage_weights(self) -> &'static [f64] {
        match self {
            Integrator::Euler => &[1.0],
            Integrator::Rk4 => &[1.0 / 6.0, 2.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0],
        }
    }
}

/// One step of `dy/dt = f(τ, y)` from τ = 0 to τ = dt. `f` also returns
/// output values (a force, a flow); the function returns the new state and the
/// stage-weighted mean of each output over the step, which for RK4 is
/// Simpson's estimate of the output's time average.
pub fn step<const N: usize, const M: usize>(
    integrator: Integrator,
    y: &[f64; N],
    dt: f64,
    mut f: impl FnMut(f64, &[f64; N]) -> ([f64; N], [f64; M]),
) -> ([f64; N], [f64; M]) {
    match integrator {
        Integrator::Euler => {
            let (k1, o1) = f(0.0, y);
            (axpy(y, dt, &k1), o1)
        }
        Integrator::Rk4 => {
            let half = 0.5 * dt;
            let (k1, o1) = f(0.0, y);
            let (k2, o2) = f(half, &axpy(y, half, &k1));
            let (k3, o3) = f(half, &axpy(y, half, &k2));
            let (k4, o4) = f(dt, &axpy(y, dt, &k3));
            let mut out = *y;
            for i in 0..N {
                out[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            let mean = std::array::from_fn(|j| (o1[j] + 2.0 * o2[j] + 2.0 * o3[j] + o4[j]) / 6.0);
            (out, mean)
        }
    }
}

fn axpy<const N: usize>(y: &[f64; N], h: f64, k: &[f64; N]) -> [f64; N] {
    let mut out = *y;
    for i in 0..N {
        out[i] += h * k[i];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_is_fourth_order_and_euler_first() {
        // y' = −y, y(0) = 1 over 1 s: global error ∝ dt^p.
        let err = |integ: Integrator, n: usize| {
            let dt = 1.0 / n as f64;
            let mut y = [1.0];
            for _ in 0..n {
                y = step(integ, &y, dt, |_, y| ([-y[0]], [0.0])).0;
            }
            (y[0] - (-1.0f64).exp()).abs()
        };
        let ratio_rk4 = err(Integrator::Rk4, 10) / err(Integrator::Rk4, 20);
        let ratio_euler = err(Integrator::Euler, 100) / err(Integrator::Euler, 200);
        assert!((ratio_rk4 - 16.0).abs() < 1.0, "rk4 ratio {ratio_rk4}");
        assert!(
            (ratio_euler - 2.0).abs() < 0.05,
            "euler ratio {ratio_euler}"
        );
    }

    #[test]
    fn rk4_output_mean_is_exact_for_cubics() {
        // Output τ³ over [0, 2]: mean = 2.
        let (_, mean) = step(Integrator::Rk4, &[0.0], 2.0, |t, _| ([0.0], [t * t * t]));
        assert!((mean[0] - 2.0).abs() < 1e-12);
    }
}

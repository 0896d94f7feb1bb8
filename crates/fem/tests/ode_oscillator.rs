//! Single-dof oscillator m u'' + c u' + k u = 0 against its closed form, for every
//! integrator: amplitude and period (from interpolated zero crossings).

use maxillo_fem::time::{integrate, Control, Method, Options, SecondOrderSystem};

struct Oscillator {
    m: f64,
    c: f64,
    k: f64,
}

impl SecondOrderSystem for Oscillator {
    fn dofs(&self) -> usize {
        1
    }
    fn mass_mul(&self, x: &[f64], out: &mut [f64]) {
        out[0] = self.m * x[0];
    }
    fn mass_solve(&self, x: &mut [f64]) {
        x[0] /= self.m;
    }
    fn damping_force(&self, _u: &[f64], v: &[f64], out: &mut [f64]) {
        out[0] = self.c * v[0];
    }
    fn internal_force(&self, u: &[f64], out: &mut [f64]) {
        out[0] = self.k * u[0];
    }
    fn tangent_mul(&self, _u: &[f64], du: &[f64], out: &mut [f64]) {
        out[0] = self.k * du[0];
    }
    fn damping_mul(&self, _u: &[f64], dv: &[f64], out: &mut [f64]) {
        out[0] = self.c * dv[0];
    }
    fn external_force(&self, _t: f64, _u: &[f64], _v: &[f64], out: &mut [f64]) {
        out[0] = 0.0;
    }
}

fn run(method: Method, zeta: f64) -> (Vec<(f64, f64)>, maxillo_fem::time::Statistics) {
    let omega = 2.0 * std::f64::consts::PI; // period 1 s undamped
    let m = 2.0;
    let osc = Oscillator {
        m,
        c: 2.0 * zeta * omega * m,
        k: omega * omega * m,
    };
    let options = Options {
        method,
        rtol: 1e-9,
        atol_u: 1e-11,
        atol_v: 1e-11,
        output_times: (1..=1000).map(|i| i as f64 * 0.003).collect(),
        ..Options::default()
    };
    let mut hist = vec![(0.0, 1.0)];
    let stats = integrate(&osc, &[1.0], &[0.0], &options, |t, u, _| {
        hist.push((t, u[0]));
        Control::Continue
    })
    .unwrap();
    (hist, stats)
}

fn exact(t: f64, zeta: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI;
    let wd = w * (1.0 - zeta * zeta).sqrt();
    (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin())
}

fn zero_crossings(hist: &[(f64, f64)]) -> Vec<f64> {
    hist.windows(2)
        .filter(|w| w[0].1 > 0.0 && w[1].1 <= 0.0)
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1))
        .collect()
}

#[test]
fn undamped_oscillator_period_and_amplitude() {
    for method in [Method::Tsit45, Method::Bdf, Method::Esdirk34] {
        let (hist, stats) = run(method, 0.0);
        let err = hist
            .iter()
            .map(|&(t, u)| (u - exact(t, 0.0)).abs())
            .fold(0.0, f64::max);
        let z = zero_crossings(&hist);
        let periods: Vec<f64> = z.windows(2).map(|w| w[1] - w[0]).collect();
        let mean = periods.iter().sum::<f64>() / periods.len() as f64;
        let amp = hist
            .iter()
            .filter(|&&(t, _)| t > 2.0)
            .map(|&(_, u)| u.abs())
            .fold(0.0, f64::max);
        println!(
            "{}: max error {err:.2e}, period {mean:.6} s, amplitude {amp:.6}, {stats:?}",
            method.name()
        );
        let tol = if method == Method::Tsit45 { 1e-6 } else { 2e-4 };
        assert!(err < tol, "{}: error {err}", method.name());
        assert!(
            (mean - 1.0).abs() < 1e-4,
            "{}: period {mean}",
            method.name()
        );
        // Sampled every 3 ms: the sampled peak is within 1 - cos(2 pi 0.0015) of 1.
        assert!(
            (amp - 1.0).abs() < 2e-4,
            "{}: amplitude {amp}",
            method.name()
        );
        assert!(stats.steps > 0 && stats.rhs_evaluations >= stats.steps);
        if method.is_implicit() {
            assert!(stats.jacobian_evaluations > 0);
        }
    }
}

#[test]
fn damped_oscillator_decay() {
    let zeta = 0.05;
    for method in [Method::Tsit45, Method::Bdf, Method::Esdirk34] {
        let (hist, _) = run(method, zeta);
        let err = hist
            .iter()
            .map(|&(t, u)| (u - exact(t, zeta)).abs())
            .fold(0.0, f64::max);
        println!("{} damped: max error {err:.2e}", method.name());
        assert!(err < 2e-4, "{}: error {err}", method.name());
    }
}

#[test]
fn callback_can_stop_and_errors_are_typed() {
    let osc = Oscillator {
        m: 1.0,
        c: 0.0,
        k: 1.0,
    };
    let options = Options {
        output_times: vec![0.5, 1.0, 1.5, 2.0],
        ..Options::default()
    };
    let mut seen = Vec::new();
    integrate(&osc, &[1.0], &[0.0], &options, |t, _, _| {
        seen.push(t);
        if t >= 1.0 {
            Control::Stop
        } else {
            Control::Continue
        }
    })
    .unwrap();
    assert_eq!(seen, vec![0.5, 1.0]);
    let few = Options {
        max_steps: 3,
        output_times: vec![100.0],
        ..Options::default()
    };
    let err = integrate(&osc, &[1.0], &[0.0], &few, |_, _, _| Control::Continue).unwrap_err();
    assert!(
        matches!(err, maxillo_fem::time::TimeError::MaxSteps { .. }),
        "{err}"
    );
    let err = integrate(&osc, &[f64::NAN], &[0.0], &options, |_, _, _| {
        Control::Continue
    })
    .unwrap_err();
    assert!(
        matches!(err, maxillo_fem::time::TimeError::NonFinite { .. }),
        "{err}"
    );
}

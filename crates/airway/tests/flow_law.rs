//! The flow law against the paper's equations 3-4 on analytic (piecewise-linear) area
//! profiles, separation point included.

use maxillo_airway::flow::{Direction, FlowSeparation};

const RHO: f64 = 1.2;

fn eq3(a0: f64, dp: f64) -> f64 {
    1.2 * a0 * (2.0 * dp / RHO).sqrt()
}

fn eq4(p1: f64, phi: f64, a1: f64, a: f64) -> f64 {
    p1 + 0.5 * RHO * phi * phi * (1.0 / (a1 * a1) - 1.0 / (a * a))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn converging_diverging_channel() {
    // A(x) = 4e-4 - 3e-4 x / 0.02 for x <= 0.02, then rising with slope 2e-4 / 0.01.
    let x: Vec<f64> = (0..=40).map(|i| i as f64 * 0.001).collect();
    let area = |x: f64| {
        if x <= 0.02 {
            4e-4 - 3e-4 * x / 0.02
        } else {
            1e-4 + 2e-4 * (x - 0.02) / 0.01
        }
    };
    let a: Vec<f64> = x.iter().map(|&x| area(x)).collect();
    let law = FlowSeparation::default();
    let (p1, p2) = (100.0, -700.0);
    let s = law.solve(&x, &a, p1, p2);
    let a0 = 1e-4;
    assert!(close(s.min_area, a0));
    assert!(close(s.x_min, 0.02));
    // 1.2 A0 reached where 1e-4 + 2e-4 (x - 0.02) / 0.01 = 1.2e-4: x = 0.021.
    assert!(close(s.x_separation, 0.021), "{}", s.x_separation);
    assert!(
        close(s.flow, eq3(a0, p1 - p2)),
        "{} {}",
        s.flow,
        eq3(a0, p1 - p2)
    );
    assert_eq!(s.direction, Direction::Forward);
    for i in 0..=400 {
        let xi = i as f64 * 0.0001;
        let expected = if xi <= 0.021 {
            eq4(p1, s.flow, 4e-4, area(xi))
        } else {
            p2
        };
        assert!(
            close(s.pressure(xi), expected),
            "x = {xi}: {} vs {expected}",
            s.pressure(xi)
        );
    }
    // At the minimum the pressure is p1 - 1.44 dp + the inlet dynamic pressure.
    let pmin = s.pressure(0.02);
    let dyn_in = 0.5 * RHO * s.flow * s.flow / (4e-4f64).powi(2);
    assert!(close(pmin, p1 - 1.44 * (p1 - p2) + dyn_in));
}

#[test]
fn monotone_diverging_and_converging_channels() {
    let x: Vec<f64> = (0..=10).map(|i| i as f64 * 0.002).collect();
    let law = FlowSeparation::default();
    // Diverging: the minimum is the inlet, separation where A = 1.2 A(0).
    let div: Vec<f64> = x.iter().map(|&x| 1e-4 * (1.0 + 10.0 * x)).collect();
    let s = law.solve(&x, &div, 500.0, 0.0);
    assert!(close(s.x_min, 0.0));
    assert!(close(s.x_separation, 0.02), "{}", s.x_separation);
    assert!(close(s.flow, eq3(1e-4, 500.0)));
    assert!(close(
        s.pressure(0.01),
        eq4(500.0, s.flow, 1e-4, 1e-4 * 1.1)
    ));
    // Converging: the area never reaches 1.2 A0 downstream: the jet leaves at the outlet.
    let conv: Vec<f64> = x.iter().map(|&x| 3e-4 - 1e-2 * x).collect();
    let s = law.solve(&x, &conv, 500.0, 0.0);
    let a_out = 1e-4;
    assert!(close(s.min_area, a_out));
    assert!(close(s.x_separation, 0.02));
    assert!(close(s.flow, a_out * (2.0 * 500.0 / RHO).sqrt()));
    assert!(close(s.pressure(0.01), eq4(500.0, s.flow, 3e-4, 2e-4)));
}

#[test]
fn flat_channel() {
    let x = [0.0, 0.01, 0.02, 0.03];
    let a = [2e-4; 4];
    let s = FlowSeparation::default().solve(&x, &a, 0.0, -300.0);
    assert!(close(s.flow, 1.0 * 2e-4 * (600.0 / RHO).sqrt()));
    // Bernoulli with A = A1 everywhere: the upstream pressure all along.
    assert!(close(s.pressure(0.015), 0.0));
    assert!(close(s.x_separation, 0.03));
}

#[test]
fn reversed_drop_reverses_the_flow() {
    let x: Vec<f64> = (0..=40).map(|i| i as f64 * 0.001).collect();
    let a: Vec<f64> = x
        .iter()
        .map(|&x| {
            if x <= 0.02 {
                4e-4 - 3e-4 * x / 0.02
            } else {
                1e-4 + 2e-4 * (x - 0.02) / 0.01
            }
        })
        .collect();
    let law = FlowSeparation::default();
    let s = law.solve(&x, &a, -400.0, 0.0);
    assert_eq!(s.direction, Direction::Backward);
    assert!(close(s.flow, -eq3(1e-4, 400.0)));
    // Upstream is now x = 0.04 (A = 5e-4); 1.2 A0 is reached going toward x = 0 at
    // 4e-4 - 3e-4 x / 0.02 = 1.2e-4: x = 0.0186666...
    let xs = (4e-4 - 1.2e-4) * 0.02 / 3e-4;
    assert!(close(s.x_separation, xs), "{} {xs}", s.x_separation);
    assert!(close(s.pressure(0.03), eq4(0.0, s.flow, 5e-4, 3e-4)));
    assert!(close(s.pressure(0.01), -400.0));
}

#[test]
fn closed_channel_carries_no_flow() {
    let x = [0.0, 0.01, 0.02, 0.03];
    let a = [3e-4, 1e-4, 0.0, 2e-4];
    let s = FlowSeparation::default().solve(&x, &a, 0.0, -800.0);
    assert!(s.closed);
    assert_eq!(s.flow, 0.0);
    assert_eq!(s.pressure(0.005), 0.0);
    assert_eq!(s.pressure(0.025), -800.0);
}

#[test]
fn separation_ratio_is_a_parameter_and_checked() {
    let x = [0.0, 0.01, 0.02];
    let a = [3e-4, 1e-4, 3e-4];
    let law = FlowSeparation::new(1.2, 1.5).unwrap();
    let s = law.solve(&x, &a, 100.0, 0.0);
    assert!(close(s.flow, 1.5e-4 * (200.0 / 1.2f64).sqrt()));
    assert!(close(s.x_separation, 0.01 + 0.01 * 0.5e-4 / 2e-4));
    assert!(FlowSeparation::new(-1.0, 1.2).is_err());
    assert!(FlowSeparation::new(1.2, 0.9).is_err());
}

//! The Newton-Raphson iteration of one increment and its line search (the module's
//! **Newton** and **Line search**), for any [`Residual`]: the static step's and the
//! implicit dynamic step's.

use super::*;

/// Mean magnitude of the nonzero entries (relative to the largest) of `f` on used dofs.
pub(crate) fn mean_force(dofs: &DofMap, f: &[f64], eps: f64) -> f64 {
    let max = f
        .iter()
        .zip(&dofs.dofs)
        .filter(|(_, d)| !matches!(d, Dof::Unused))
        .fold(0.0f64, |m, (v, _)| m.max(v.abs()));
    // Summed relative to the largest, so that large finite forces cannot overflow.
    let (mut sum, mut n) = (0.0, 0usize);
    for (v, d) in f.iter().zip(&dofs.dofs) {
        if !matches!(d, Dof::Unused) && v.abs() > eps * max && v.abs() > 0.0 {
            sum += v.abs() / max;
            n += 1;
        }
    }
    if n == 0 {
        0.0
    } else {
        sum / n as f64 * max
    }
}

fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// A problem the Newton loop solves: the residual on the free equations at a full
/// displacement, with the matrix in `System::values` when `tangent`.
pub(crate) trait Residual {
    /// Residual (free equations), the force magnitude scale `q` of this state, and the
    /// full internal forces.
    fn evaluate(
        &mut self,
        sys: &mut System,
        u: &[f64],
        tangent: bool,
        dfix: Option<&[f64]>,
    ) -> Result<(Vec<f64>, f64), Failure>;
}

/// Newton-Raphson with line search from `u` (full vector, updated in place); the prescribed
/// dofs move by `dfix` in the first iteration. `q_avg` is the running force average of
/// the step (sum over completed increments, count).
pub(crate) fn newton(
    sys: &mut System,
    problem: &mut dyn Residual,
    u: &mut [f64],
    dfix: &[f64],
    controls: &Controls,
    q_hist: (f64, usize),
) -> Result<(IncrementRecord, f64), Failure> {
    let u_start = u.to_vec();
    let has_dfix = dfix.iter().any(|&d| d != 0.0);
    let (mut r, q0) = problem.evaluate(sys, u, true, has_dfix.then_some(dfix))?;
    let q_of = |q: f64| {
        let qa = (q_hist.0 + q) / (q_hist.1 + 1) as f64;
        if q_hist.1 == 0 && controls.initial_flux > 0.0 {
            controls.initial_flux
        } else {
            qa
        }
    };
    let mut record = IncrementRecord {
        number: 0,
        time: 0.0,
        size: 0.0,
        iterations: 0,
        cutbacks: 0,
        indefinite: 0,
        residuals: Vec::new(),
        corrections: Vec::new(),
    };
    let mut q = q_of(q0);
    let r0 = amax(&r);
    if !r0.is_finite() || !q.is_finite() {
        return Err(Failure::Diverged);
    }
    if !has_dfix && (r0 <= controls.zero_flux * q || r0 == 0.0) {
        return Ok((record, q0));
    }
    let equations = sys.dofs.equations.clone();
    let fixed: Vec<usize> = sys.dofs.fixed.iter().map(|&(g, _)| g).collect();
    let mut first = true;
    let mut history: Vec<f64> = Vec::new();
    loop {
        if record.iterations >= controls.max_iterations {
            return Err(Failure::TooManyIterations(record.iterations));
        }
        if sys.factor(None)? {
            record.indefinite += 1;
        }
        let mut du = r.clone();
        sys.solve(&mut du)?;
        record.iterations += 1;
        let s0: f64 = du.iter().zip(&r).map(|(a, b)| a * b).sum();
        let base = u.to_vec();
        let set = |u: &mut [f64], eta: f64| {
            for (eq, &g) in equations.iter().enumerate() {
                u[g] = base[g] + eta * du[eq];
            }
            if first {
                for &g in &fixed {
                    u[g] = base[g] + dfix[g];
                }
            }
        };
        set(u, 1.0);
        let mut eta = 1.0;
        let mut trial = problem.evaluate(sys, u, true, None);
        if controls.line_search {
            (eta, trial) = line_search(sys, problem, u, &set, &du, s0, trial)?;
        }
        let (r_new, q_new) = trial?;
        first = false;
        r = r_new;
        q = q_of(q_new).max(q);
        let rmax = amax(&r);
        let cmax = eta * amax(&du);
        let dumax = u
            .iter()
            .zip(&u_start)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let qq = if q > 0.0 { q } else { 1.0 };
        record.residuals.push(rmax / qq);
        record
            .corrections
            .push(if dumax > 0.0 { cmax / dumax } else { 0.0 });
        // An overflowing residual never passes the tests below (inf <= inf).
        if !rmax.is_finite() || !q.is_finite() {
            return Err(Failure::Diverged);
        }
        let small_residual = rmax <= controls.zero_flux * q || rmax == 0.0;
        if small_residual || (rmax <= controls.residual * q && cmax <= controls.correction * dumax)
        {
            return Ok((record, q_new));
        }
        history.push(rmax);
        let n = history.len();
        if n >= controls.divergence_check.max(3)
            && history[n - 1] > history[n - 2]
            && history[n - 2] > history[n - 3]
        {
            return Err(Failure::Diverged);
        }
    }
}

/// The result of evaluating the residual at a trial state.
type Trial = Result<(Vec<f64>, f64), Failure>;

/// The line search of a Newton iteration: when the full step `du` leaves more than half of
/// the directional residual s0 = du . r (or inverts an element), a secant search on
/// s(eta) = du . r(u + eta du) over at most five trials; returns the step length kept and
/// the residual evaluated there (the full step's when none is better). `set(u, eta)` puts
/// `u` at the trial state.
fn line_search(
    sys: &mut System,
    problem: &mut dyn Residual,
    u: &mut [f64],
    set: &dyn Fn(&mut [f64], f64),
    du: &[f64],
    s0: f64,
    mut trial: Trial,
) -> Result<(f64, Trial), Failure> {
    let mut eta = 1.0;
    let needs = match &trial {
        Err(Failure::Inverted { .. }) => true,
        Ok((r1, _)) => {
            let s1: f64 = du.iter().zip(r1).map(|(a, b)| a * b).sum();
            s1.abs() > 0.5 * s0.abs()
        }
        Err(_) => false,
    };
    if needs {
        let mut best: Option<(f64, f64)> = None;
        let (mut lo, mut s_lo) = (0.0, s0);
        let mut hi_s = match &trial {
            Ok((r1, _)) => Some(du.iter().zip(r1).map(|(a, b)| a * b).sum::<f64>()),
            Err(_) => None,
        };
        let mut hi = 1.0;
        for _ in 0..5 {
            let next = match hi_s {
                // Secant on s(eta) between lo and hi, kept inside (lo, hi).
                Some(sh) if (s_lo - sh).abs() > 0.0 => {
                    let x = lo + (hi - lo) * s_lo / (s_lo - sh);
                    x.clamp(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
                }
                _ => 0.5 * (lo + hi),
            };
            let eta_try = next.max(0.05);
            set(u, eta_try);
            match problem.evaluate(sys, u, false, None) {
                Ok((rt, _)) => {
                    let st: f64 = du.iter().zip(&rt).map(|(a, b)| a * b).sum();
                    if best.is_none_or(|(_, sb)| st.abs() < sb.abs()) {
                        best = Some((eta_try, st));
                    }
                    if st.abs() <= 0.5 * s0.abs() {
                        break;
                    }
                    if st.signum() == s_lo.signum() {
                        lo = eta_try;
                        s_lo = st;
                    } else {
                        hi = eta_try;
                        hi_s = Some(st);
                    }
                }
                Err(Failure::Inverted { .. }) => {
                    hi = eta_try;
                    hi_s = None;
                }
                Err(e) => return Err(e),
            }
        }
        let keep_full = matches!(
            (&trial, best),
            (Ok((r1, _)), Some((_, sb)))
                if du.iter().zip(r1).map(|(a, b)| a * b).sum::<f64>().abs() <= sb.abs()
        );
        match best {
            Some((e, _)) if !keep_full => {
                eta = e;
                set(u, eta);
                trial = problem.evaluate(sys, u, true, None);
            }
            // The full step stands; evaluate it again so that the problem's
            // last state is this one.
            _ => {
                set(u, 1.0);
                trial = problem.evaluate(sys, u, true, None);
            }
        }
    }
    Ok((eta, trial))
}

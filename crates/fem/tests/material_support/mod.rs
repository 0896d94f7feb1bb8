//! Finite-difference checks and deformation generators shared by the material tests.
#![allow(dead_code, non_snake_case)]

use maxillo_fem::material::hyperelastic::{volumetric_stress_tangent, Hyperelastic};
use maxillo_fem::material::VOIGT;
use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3};

/// splitmix64: a deterministic generator, so failures reproduce.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn rotation(&mut self) -> Matrix3<f64> {
        let axis = Vector3::new(
            self.uniform(-1.0, 1.0),
            self.uniform(-1.0, 1.0),
            self.uniform(-1.0, 1.0),
        );
        let angle = self.uniform(-3.0, 3.0);
        Rotation3::from_scaled_axis(axis.normalize() * angle).into_inner()
    }
    /// `I + H`, entries of `H` in `[-0.05, 0.05]`.
    pub fn near_identity(&mut self) -> Matrix3<f64> {
        Matrix3::identity() + Matrix3::from_fn(|_, _| self.uniform(-0.05, 0.05))
    }
    /// `R1 diag(l) (I + g e_i e_j) R2` with stretches in [0.6, 1.6], shear in [-0.5, 0.5].
    pub fn large(&mut self) -> Matrix3<f64> {
        let d = Matrix3::from_diagonal(&Vector3::new(
            self.uniform(0.6, 1.6),
            self.uniform(0.6, 1.6),
            self.uniform(0.6, 1.6),
        ));
        let mut s = Matrix3::identity();
        let i = (self.next_u64() % 3) as usize;
        let j = (i + 1 + (self.next_u64() % 2) as usize) % 3;
        s[(i, j)] = self.uniform(-0.5, 0.5);
        self.rotation() * d * s * self.rotation()
    }
}

/// A symmetric perturbation of `C` along Voigt component `b`: `h` on a normal component,
/// `h / 2` on each of the two shear entries (engineering shear `h`).
fn perturb(c: &Matrix3<f64>, b: usize, h: f64) -> Matrix3<f64> {
    let (k, l) = VOIGT[b];
    let mut out = *c;
    if k == l {
        out[(k, k)] += h;
    } else {
        out[(k, l)] += 0.5 * h;
        out[(l, k)] += 0.5 * h;
    }
    out
}

/// `S = 2 dW/dC` by central differences of `w`.
pub fn fd_stress(w: &dyn Fn(&Matrix3<f64>) -> f64, c: &Matrix3<f64>, h: f64) -> Matrix3<f64> {
    let mut s = Matrix3::zeros();
    for (b, &(k, l)) in VOIGT.iter().enumerate() {
        // dW along an engineering-shear perturbation h is dW/dC_kl h (normal) or
        // (dW/dC_kl + dW/dC_lk) h / 2 = dW/dC_kl h (shear).
        let d = (w(&perturb(c, b, h)) - w(&perturb(c, b, -h))) / (2.0 * h);
        s[(k, l)] = 2.0 * d;
        s[(l, k)] = 2.0 * d;
    }
    s
}

/// `CC = 2 dS/dC` by central differences of `s`, in the Voigt convention of the library
/// (`dS = CC dE`, engineering shear).
pub fn fd_tangent(
    s: &dyn Fn(&Matrix3<f64>) -> Matrix3<f64>,
    c: &Matrix3<f64>,
    h: f64,
) -> Matrix6<f64> {
    let mut cc = Matrix6::zeros();
    for b in 0..6 {
        // dC with engineering component h is dE with engineering component h / 2.
        let ds = (s(&perturb(c, b, h)) - s(&perturb(c, b, -h))) / (2.0 * h);
        for (a, &(i, j)) in VOIGT.iter().enumerate() {
            cc[(a, b)] = 2.0 * ds[(i, j)];
        }
    }
    cc
}

/// max |a - b| / max |b|, with `floor` guarding a zero reference.
pub fn rel<const R: usize, const C: usize>(
    a: &nalgebra::SMatrix<f64, R, C>,
    b: &nalgebra::SMatrix<f64, R, C>,
    floor: f64,
) -> f64 {
    (a - b).amax() / b.amax().max(floor)
}

/// Worst relative finite-difference errors of a law over a set of deformation gradients.
#[derive(Debug, Default, Clone, Copy)]
pub struct FdErrors {
    pub stress: f64,
    pub tangent: f64,
    pub dev_stress: f64,
    pub dev_tangent: f64,
    /// |coupled - (deviatoric + volumetric)|, relative, stress and tangent together.
    pub split: f64,
    /// |stress() - stress_tangent().stress|, relative.
    pub stress_only: f64,
    /// Asymmetry of the tangent, relative.
    pub asymmetry: f64,
}

impl FdErrors {
    pub fn summary(&self) -> String {
        format!(
            "S {:.1e}  CC {:.1e}  S_dev {:.1e}  CC_dev {:.1e}  split {:.1e}",
            self.stress, self.tangent, self.dev_stress, self.dev_tangent, self.split
        )
    }

    fn max(self, o: FdErrors) -> FdErrors {
        FdErrors {
            stress: self.stress.max(o.stress),
            tangent: self.tangent.max(o.tangent),
            dev_stress: self.dev_stress.max(o.dev_stress),
            dev_tangent: self.dev_tangent.max(o.dev_tangent),
            split: self.split.max(o.split),
            stress_only: self.stress_only.max(o.stress_only),
            asymmetry: self.asymmetry.max(o.asymmetry),
        }
    }
}

/// Finite-difference errors of `law` at `C = F^T F`; `scale` is a modulus of the law
/// (floor for relative errors at small stress).
pub fn fd_errors(law: &dyn Hyperelastic, f: &Matrix3<f64>, scale: f64) -> FdErrors {
    let c = f.transpose() * f;
    let h_w = 1e-5;
    let h_s = 1e-6;
    let st = law.stress_tangent(&c);
    let dev = law.deviatoric_stress_tangent(&c);
    let vol = volumetric_stress_tangent(&c, &law.volumetric(c.determinant().sqrt()));
    let s_fd = fd_stress(&|c| law.energy(c), &c, h_w);
    let cc_fd = fd_tangent(&|c| law.stress(c), &c, h_s);
    let sd_fd = fd_stress(&|c| law.deviatoric_energy(c), &c, h_w);
    let ccd_fd = fd_tangent(&|c| law.deviatoric_stress_tangent(c).stress, &c, h_s);
    let floor = 1e-3 * scale;
    FdErrors {
        stress: rel(&s_fd, &st.stress, floor),
        tangent: rel(&cc_fd, &st.tangent, scale),
        dev_stress: rel(&sd_fd, &dev.stress, floor),
        dev_tangent: rel(&ccd_fd, &dev.tangent, scale),
        split: rel(&(dev.stress + vol.stress), &st.stress, floor).max(rel(
            &(dev.tangent + vol.tangent),
            &st.tangent,
            scale,
        )),
        stress_only: rel(&law.stress(&c), &st.stress, floor),
        asymmetry: (st.tangent - st.tangent.transpose()).amax() / st.tangent.amax(),
    }
}

/// Worst errors over `n` near-identity and `n` large deformations; `skip` rejects a
/// deformation (e.g. one within a finite-difference step of a kink of the law).
pub fn fd_sweep(
    law: &dyn Hyperelastic,
    seed: u64,
    n: usize,
    scale: f64,
    skip: &dyn Fn(&Matrix3<f64>) -> bool,
) -> (FdErrors, FdErrors) {
    let mut rng = Rng(seed);
    let mut near = FdErrors::default();
    let mut far = FdErrors::default();
    let mut done = (0, 0);
    while done.0 < n || done.1 < n {
        let (f, is_near) = if done.0 < n {
            (rng.near_identity(), true)
        } else {
            (rng.large(), false)
        };
        if skip(&f) {
            continue;
        }
        let e = fd_errors(law, &f, scale);
        if is_near {
            near = near.max(e);
            done.0 += 1;
        } else {
            far = far.max(e);
            done.1 += 1;
        }
    }
    (near, far)
}

/// Asserts the brief's tolerances and prints the measured errors.
pub fn assert_fd(label: &str, (near, far): (FdErrors, FdErrors)) {
    println!("{label}: near identity {}", near.summary());
    println!("{label}: large strain  {}", far.summary());
    for e in [near, far] {
        assert!(e.stress < 1e-6, "{label}: S vs 2 dW/dC {e:?}");
        assert!(e.dev_stress < 1e-6, "{label}: S_dev vs 2 dW_dev/dC {e:?}");
        assert!(e.tangent < 1e-5, "{label}: CC vs 2 dS/dC {e:?}");
        assert!(e.dev_tangent < 1e-5, "{label}: CC_dev vs 2 dS_dev/dC {e:?}");
        assert!(e.split < 1e-12, "{label}: split {e:?}");
        assert!(e.stress_only < 1e-13, "{label}: stress() {e:?}");
        assert!(e.asymmetry < 1e-14, "{label}: asymmetric tangent {e:?}");
    }
}

/// Checks objectivity: `S(QF) = S(F)`, `sigma(QF) = Q sigma(F) Q^T`; returns the worst
/// relative error.
pub fn objectivity_error(law: &dyn Hyperelastic, seed: u64, n: usize, scale: f64) -> f64 {
    let mut rng = Rng(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..n {
        let f = rng.large();
        let q = rng.rotation();
        let qf = q * f;
        let s = law.stress(&(f.transpose() * f));
        let s_q = law.stress(&(qf.transpose() * qf));
        let sig = law.cauchy(&f);
        let sig_q = law.cauchy(&qf);
        worst = worst
            .max(rel(&s_q, &s, scale))
            .max(rel(&sig_q, &(q * sig * q.transpose()), scale));
    }
    worst
}

/// Solves `g(x) = 0` for a small vector `x` by Newton with a finite-difference Jacobian.
pub fn newton<const N: usize>(
    mut x: nalgebra::SVector<f64, N>,
    g: impl Fn(&nalgebra::SVector<f64, N>) -> nalgebra::SVector<f64, N>,
    tol: f64,
) -> nalgebra::SVector<f64, N> {
    for _ in 0..100 {
        let r = g(&x);
        if r.amax() < tol {
            return x;
        }
        let mut jac = nalgebra::DMatrix::<f64>::zeros(N, N);
        for k in 0..N {
            let mut xp = x;
            let mut xm = x;
            xp[k] += 1e-7;
            xm[k] -= 1e-7;
            let col = (g(&xp) - g(&xm)) / 2e-7;
            for i in 0..N {
                jac[(i, k)] = col[i];
            }
        }
        let dx = jac
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(r.as_slice()))
            .expect("regular Jacobian");
        for i in 0..N {
            x[i] -= dx[i];
        }
    }
    panic!("Newton did not converge at {x:?}");
}

//! The model linearised about static equilibrium (paper eq. 13, re-derived from the corrected
//! eq. 3, paper-notes P5), and its natural frequencies and damping ratios.
use nalgebra::{Matrix2, SMatrix, SymmetricEigen};

use crate::model::params::Params;

/// `ẋ = A x + B u + E w` with `x` the [`crate::model::plant::State`], `u = [u1, u2]` (N) and
/// `w = [zg1, zg2, żg1, żg2]` (m, m/s).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// State matrix, 8×8.
    pub a: SMatrix<f64, 8, 8>,
    /// Actuator input matrix, 8×2.
    pub b: SMatrix<f64, 8, 2>,
    /// Road input matrix, 8×4.
    pub e: SMatrix<f64, 8, 4>,
}

/// One vibration mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// `"heave"`, `"pitch"`, `"wheel_hop_front"` or `"wheel_hop_rear"`: the coordinate that holds
    /// most of the mode's kinetic energy.
    pub name: &'static str,
    /// Undamped natural frequency `√(eig(M⁻¹K))`, Hz.
    pub undamped_hz: f64,
    /// Natural frequency `|λ|` of the matching eigenvalue pair of A, Hz.
    pub natural_hz: f64,
    /// Damping ratio `−Re λ / |λ|`.
    pub damping_ratio: f64,
}

type Matrix4 = SMatrix<f64, 4, 4>;

/// Mass, damping and stiffness of the linear model in coordinates `[zs, φ, zu1, zu2]`, and the
/// tire stiffness and damping matrices.
fn mck(p: &Params) -> (Matrix4, Matrix4, Matrix4, Matrix2<f64>, Matrix2<f64>) {
    // Corner kinematics: [zs1, zs2] = T [zs, φ].
    let t = Matrix2::new(1.0, -p.a, 1.0, p.b);
    let block = |front: f64, rear: f64| {
        let d = Matrix2::new(front, 0.0, 0.0, rear);
        let mut m = Matrix4::zeros();
        m.fixed_view_mut::<2, 2>(0, 0).copy_from(&(t.transpose() * d * t));
        m.fixed_view_mut::<2, 2>(0, 2).copy_from(&(-t.transpose() * d));
        m.fixed_view_mut::<2, 2>(2, 0).copy_from(&(-d * t));
        m.fixed_view_mut::<2, 2>(2, 2).copy_from(&d);
        m
    };
    let kt = Matrix2::new(p.kt_front, 0.0, 0.0, p.kt_rear);
    let ct = Matrix2::new(p.ct_front, 0.0, 0.0, p.ct_rear);
    let mut k = block(p.ks_front, p.ks_rear);
    let mut c = block(p.cs_front, p.cs_rear);
    let mut kv = k.fixed_view_mut::<2, 2>(2, 2);
    kv += kt;
    let mut cv = c.fixed_view_mut::<2, 2>(2, 2);
    cv += ct;
    let m = Matrix4::from_diagonal(&nalgebra::Vector4::new(
        p.body_mass,
        p.pitch_inertia,
        p.unsprung_mass_front,
        p.unsprung_mass_rear,
    ));
    (m, c, k, kt, ct)
}

/// Linearise the plant with parameters `p` about static equilibrium.
pub fn linearize(p: &Params) -> LinearModel {
    let (m, c, k, kt, ct) = mck(p);
    let m_inv = m.try_inverse().unwrap_or_else(SMatrix::zeros);
    let mut a = SMatrix::<f64, 8, 8>::zeros();
    a.fixed_view_mut::<4, 4>(0, 4).copy_from(&SMatrix::<f64, 4, 4>::identity());
    a.fixed_view_mut::<4, 4>(4, 0).copy_from(&(-m_inv * k));
    a.fixed_view_mut::<4, 4>(4, 4).copy_from(&(-m_inv * c));
    // Actuator force u_i acts up on the body corner i and down on wheel i.
    let mut force_map = SMatrix::<f64, 4, 2>::zeros();
    force_map.fixed_view_mut::<2, 2>(0, 0).copy_from(&Matrix2::new(1.0, 1.0, -p.a, p.b));
    force_map.fixed_view_mut::<2, 2>(2, 0).copy_from(&(-Matrix2::identity()));
    let mut b = SMatrix::<f64, 8, 2>::zeros();
    b.fixed_view_mut::<4, 2>(4, 0).copy_from(&(m_inv * force_map));
    let mut road_map = SMatrix::<f64, 4, 4>::zeros();
    road_map.fixed_view_mut::<2, 2>(2, 0).copy_from(&kt);
    road_map.fixed_view_mut::<2, 2>(2, 2).copy_from(&ct);
    let mut e = SMatrix::<f64, 8, 4>::zeros();
    e.fixed_view_mut::<4, 4>(4, 0).copy_from(&(m_inv * road_map));
    LinearModel { a, b, e }
}

const MODE_NAMES: [&str; 4] = ["heave", "pitch", "wheel_hop_front", "wheel_hop_rear"];

/// The four vibration modes of the linear model, sorted by frequency.
pub fn modes(p: &Params) -> Vec<Mode> {
    let (m, _, k, _, _) = mck(p);
    let m_isqrt = m.map(|v| if v > 0.0 { 1.0 / v.sqrt() } else { 0.0 });
    let sym = SymmetricEigen::new(m_isqrt * k * m_isqrt);
    // Name each mode after the coordinate holding most of its kinetic energy, one name per mode:
    // the assignment (of 24) that maximises the total energy fraction.
    let energy = |mode: usize, coord: usize| sym.eigenvectors[(coord, mode)].powi(2);
    let mut best = ([0usize, 1, 2, 3], f64::NEG_INFINITY);
    for perm in permutations4() {
        let score: f64 = (0..4).map(|mode| energy(mode, perm[mode])).sum();
        if score > best.1 {
            best = (perm, score);
        }
    }
    let eig = linearize(p).a.complex_eigenvalues();
    let mut used = [false; 8];
    let mut out: Vec<Mode> = (0..4)
        .map(|mode| {
            let omega = sym.eigenvalues[mode].max(0.0).sqrt();
            let (j, lambda) = eig
                .iter()
                .enumerate()
                .filter(|(j, l)| l.im >= 0.0 && !used[*j])
                .min_by(|(_, x), (_, y)| (x.norm() - omega).abs().total_cmp(&(y.norm() - omega).abs()))
                .map(|(j, l)| (j, *l))
                .unwrap_or((0, nalgebra::Complex::new(0.0, 0.0)));
            used[j] = true;
            let two_pi = 2.0 * std::f64::consts::PI;
            Mode {
                name: MODE_NAMES[best.0[mode]],
                undamped_hz: omega / two_pi,
                natural_hz: lambda.norm() / two_pi,
                damping_ratio: if lambda.norm() > 0.0 { -lambda.re / lambda.norm() } else { 0.0 },
            }
        })
        .collect();
    out.sort_by(|x, y| x.undamped_hz.total_cmp(&y.undamped_hz));
    out
}

fn permutations4() -> impl Iterator<Item = [usize; 4]> {
    (0..256usize).filter_map(|code| {
        let perm = [code & 3, (code >> 2) & 3, (code >> 4) & 3, (code >> 6) & 3];
        let mut seen = [false; 4];
        perm.iter().all(|&i| !std::mem::replace(&mut seen[i], true)).then_some(perm)
    })
}

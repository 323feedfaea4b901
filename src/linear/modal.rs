//! The fused recurrence in the real modal coordinates of A: two lane-wise multiply-adds per step
//! in place of the dense product.

use super::discretisation::{Discretisation, ROWS};
use super::fused::OutputRows;
use super::simd::{madd, Advance};
use super::LinearSystem;
use crate::model::{MatX, MatXW, VecX, NQ, NX};
use nalgebra::{Complex, SVector};

/// Largest entry of V⁻¹ΦV outside its 2×2 diagonal blocks, relative to its largest entry, for
/// which the modal form is used. With an accurate, well-conditioned V those entries are rounding:
/// about 1e-15, up to a few 1e-13 for cars with two modes of nearly the same frequency. A
/// nearly defective A (a mode near critical damping with no coupling to break the tie) gives an
/// ill-conditioned V and 1e-8. The modal form drops them, which perturbs Φ by that much; over a
/// run a mode sums what they couple into it for up to 1/|e^{λ_a Δt} − e^{λ_b Δt}| steps, and the
/// two forms agree to 1e-10 on the worst random cars of the tests.
const MODAL_TOLERANCE: f64 = 1e-12;

/// Largest condition number ‖V‖₁‖V⁻¹‖₁ of the eigenbasis for which the modal form is used. The
/// modal recurrence carries ζ = V⁻¹x, so its rounding reaches x magnified by up to the condition
/// number: the shipped cars' bases have 34 (sedan), 80 (truck) and 120 (SUV), while a random car
/// with an overdamped corner whose slow roots sit among the body modes had 5.6e3 and drifted
/// 2.9e-9 from the dense recurrence over 3000 steps at 1e-4 s (the dense form is the reference;
/// both are the same exact recurrence). Above the bound the stepper takes the dense form.
const MAX_CONDITION: f64 = 1e3;

/// The recurrence in the real modal coordinates of A.
///
/// With A V = V Λ, Λ real block diagonal (a 2×2 block per complex pair, a real pair of
/// eigenvalues sharing one), T = V⁻¹ΦV = exp(ΛΔt) is block diagonal too. In z = V⁻¹x the
/// recurrence is z_{k+1} = T z_k + G₀ d_k + G₁ d_{k+1} (G = V⁻¹Γ); in ζ_k = z_k − G₁ d_k it
/// needs d_k alone, ζ_{k+1} = T ζ_k + (T G₁ + G₀) d_k, and T ζ is two lane-wise multiply-adds,
/// p⊙ζ + q⊙swap(ζ), with swap exchanging the two coordinates of each block. With
/// x_k = V(ζ_k + G₁ d_k) the outputs C x_k + E d_k + F d_{k+1} are
/// (C V) ζ_k + (C V G₁ + E) d_k + F d_{k+1}. Nothing is approximated: it is the exact recurrence in
/// another basis.
pub(super) struct Modal {
    /// Row r of T ζ is p_r ζ_r + q_r ζ_{r^1}: the diagonal and the off-diagonal of each block.
    p: [f64; ROWS],
    q: [f64; ROWS],
    /// Columns of T G₁ + G₀.
    input: [[f64; ROWS]; 4],
    /// The output rows over [ζ_k; d_k; d_{k+1}], column-major, three rows padded to four.
    output: [[f64; 4]; NX + 8],
    /// V and G₁, to give back x.
    basis: MatX,
    lift: MatXW,
    zeta: [f64; ROWS],
}

impl Modal {
    /// None when A has no real eigenbasis in which Φ is block diagonal to [`MODAL_TOLERANCE`], or
    /// when that basis is conditioned worse than [`MAX_CONDITION`].
    pub(super) fn new(
        system: &LinearSystem,
        disc: &Discretisation,
        outputs: &OutputRows,
    ) -> Option<Modal> {
        let basis = real_eigenbasis(system)?;
        let inverse = basis.try_inverse()?;
        if norm_1(&basis) * norm_1(&inverse) > MAX_CONDITION {
            return None;
        }
        let t = block_part(&(inverse * disc.phi * basis))?;
        let lift = inverse * disc.gamma1;
        let input = t * lift + inverse * disc.gamma0;
        let state_out = outputs.state * basis;
        let now = state_out * lift + outputs.now;
        let mut modal = Modal {
            p: [0.0; ROWS],
            q: [0.0; ROWS],
            input: [[0.0; ROWS]; 4],
            output: [[0.0; 4]; NX + 8],
            basis,
            lift,
            zeta: [0.0; ROWS],
        };
        for r in 0..NX {
            modal.p[r] = t[(r, r)];
            modal.q[r] = t[(r, r ^ 1)];
            for i in 0..4 {
                modal.input[i][r] = input[(r, i)];
            }
        }
        for c in 0..3 {
            for j in 0..NX {
                modal.output[j][c] = state_out[(c, j)];
            }
            for i in 0..4 {
                modal.output[NX + i][c] = now[(c, i)];
                modal.output[NX + 4 + i][c] = outputs.next[(c, i)];
            }
        }
        Some(modal)
    }

    /// x = V(ζ + G₁ d) at road-height deviation `d`.
    pub(super) fn state(&self, d: &[f64; 4]) -> [f64; NX] {
        let zeta = VecX::from_fn(|r, _| self.zeta[r]);
        let x = self.basis * (zeta + self.lift * SVector::from(*d));
        x.into()
    }
}

impl Advance for Modal {
    /// d_k and d_{k+1}.
    type Input = ([f64; 4], [f64; 4]);
    type Output = [f64; 4];

    /// Advances ζ from d_k to d_{k+1} and gives the outputs at t_k in four lanes, the fourth
    /// zero: with only three live the compiler splits the evaluation into a pair and a scalar.
    #[inline(always)]
    fn advance<const FMA: bool>(&mut self, (d, next): ([f64; 4], [f64; 4])) -> [f64; 4] {
        let zeta = &self.zeta;
        // Four accumulators quarter the chain of multiply-adds through each output, which the
        // indexing waits on.
        let mut acc = [[0.0; 4]; 4];
        for i in 0..4 {
            acc[i] = madd::<FMA, 4>(&self.output[NX + i], &[d[i]; 4], acc[i]);
            acc[i] = madd::<FMA, 4>(&self.output[NX + 4 + i], &[next[i]; 4], acc[i]);
        }
        for j in 0..NX {
            acc[j % 4] = madd::<FMA, 4>(&self.output[j], &[zeta[j]; 4], acc[j % 4]);
        }
        // The input terms first, so that only p⊙ζ + q⊙swap(ζ) lies on the chain from one step to
        // the next.
        let mut w = [0.0; ROWS];
        for (column, &di) in self.input.iter().zip(&d) {
            w = madd::<FMA, ROWS>(column, &[di; ROWS], w);
        }
        let swapped = std::array::from_fn(|r| zeta[r ^ 1]);
        w = madd::<FMA, ROWS>(&self.q, &swapped, w);
        self.zeta = madd::<FMA, ROWS>(&self.p, zeta, w);
        std::array::from_fn(|r| (acc[0][r] + acc[1][r]) + (acc[2][r] + acc[3][r]))
    }
}

/// The largest absolute column sum: the matrix norm induced by the 1-norm.
fn norm_1(m: &MatX) -> f64 {
    m.abs().row_sum().max()
}

/// A real basis V with A V = V Λ, Λ block diagonal in 2×2 blocks: for each complex pair σ ± iω
/// with eigenvector v, the columns Re v and Im v (A Re v = σ Re v − ω Im v,
/// A Im v = ω Re v + σ Im v); then the eigenvectors of the real eigenvalues in ascending order, an
/// even number of them, two to a block. None if an eigenvalue is not finite or an eigenvector
/// cannot be found.
fn real_eigenbasis(system: &LinearSystem) -> Option<MatX> {
    let eigenvalues = crate::modes::eigenvalues(&system.state_space.a).ok()?;
    let mut reals: Vec<f64> = eigenvalues
        .iter()
        .filter(|l| l.im == 0.0)
        .map(|l| l.re)
        .collect();
    reals.sort_by(f64::total_cmp);
    let mut columns = Vec::with_capacity(NX);
    for &l in eigenvalues.iter().filter(|l| l.im > 0.0) {
        let v = eigenvector(system, l)?;
        columns.push(v.map(|c| c.re).normalize());
        columns.push(v.map(|c| c.im).normalize());
    }
    for l in reals {
        columns.push(
            eigenvector(system, Complex::from(l))?
                .map(|c| c.re)
                .normalize(),
        );
    }
    (columns.len() == NX).then(|| MatX::from_columns(&columns))
}

/// The eigenvector of A for λ, turned in the complex plane so that its real and imaginary parts
/// are orthogonal (for a real λ the imaginary part then vanishes): each part can then be scaled to
/// unit length and a pair's block is as well conditioned as its eigenvector. The start is [q; λq]
/// with q the null vector of λ²M + λC + K; two steps of inverse iteration on A − λI then bring
/// it to A's own rounding (V⁻¹AV off its blocks falls from about 1e-13 to 1e-15 of its largest
/// entry). None if A − λI has an exactly zero pivot.
fn eigenvector(system: &LinearSystem, l: Complex<f64>) -> Option<SVector<Complex<f64>, NX>> {
    let q = crate::modes::quadratic_null_vector(&system.model, l)?;
    let mut v =
        SVector::<Complex<f64>, NX>::from_fn(|r, _| if r < NQ { q[r] } else { l * q[r - NQ] });
    let shifted = system.state_space.a.map(Complex::from) - MatX::identity().map(Complex::from) * l;
    let lu = shifted.lu();
    for _ in 0..2 {
        v = lu.solve(&v)?;
        v.unscale_mut(v.norm());
    }
    // Turning v by e^{iθ} turns vᵀv (no conjugate) by e^{2iθ}; its imaginary part is
    // 2 Re v · Im v.
    let s: Complex<f64> = v.iter().map(|c| c * c).sum();
    Some(v * Complex::from_polar(1.0, -s.arg() / 2.0))
}

/// The 2×2 diagonal blocks of `t`, or None if an entry outside them exceeds [`MODAL_TOLERANCE`]
/// of the largest entry (or is not finite).
fn block_part(t: &MatX) -> Option<MatX> {
    if !t.iter().all(|v| v.is_finite()) {
        return None;
    }
    let bound = MODAL_TOLERANCE * t.abs().max();
    let mut blocks = MatX::zeros();
    for r in 0..NX {
        for c in 0..NX {
            if r / 2 == c / 2 {
                blocks[(r, c)] = t[(r, c)];
            } else if t[(r, c)].abs() > bound {
                return None;
            }
        }
    }
    Some(blocks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_modal_check_keeps_the_blocks_and_refuses_coupling_between_them() {
        let mut t = MatX::from_fn(|r, c| {
            if r / 2 == c / 2 {
                0.9 + 0.01 * (r + c) as f64
            } else {
                0.0
            }
        });
        let blocks = block_part(&t).expect("block diagonal");
        assert_eq!(blocks, t);
        // Rounding-sized coupling is dropped; coupling above the tolerance is refused.
        t[(0, 5)] = 0.1 * MODAL_TOLERANCE;
        assert_eq!(block_part(&t).expect("within tolerance")[(0, 5)], 0.0);
        t[(0, 5)] = 10.0 * MODAL_TOLERANCE;
        assert!(block_part(&t).is_none());
        t[(0, 5)] = 0.0;
        t[(3, 3)] = f64::NAN;
        assert!(block_part(&t).is_none());
    }
}

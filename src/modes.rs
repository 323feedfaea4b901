//! Natural frequencies, damping and mode shapes of the linear model.
//!
//! Undamped modes solve K φ = ω² M φ, symmetrised as (L⁻¹ K L⁻ᵀ) y = ω² y with M = L Lᵀ. Damped
//! modes are the eigenvalues λ of the 14-state matrix; each is matched to an undamped mode by the
//! overlap of its eigenvector with the undamped shape, so that "the pitch mode" means the same
//! motion in both columns. Every mode is named by the motion that holds most of its kinetic energy.

use crate::limits::MAX_SOLVER_ITERATIONS;
use crate::linear::StateSpace;
use crate::model::{MatQ, MatX, Model, VecQ, NQ, NX};
use nalgebra::{Complex, SMatrix, SVector, Schur, SymmetricEigen, SVD};
use std::f64::consts::PI;

/// The generalised coordinates a mode shape lists, in order, with their units.
pub(crate) const COORDINATES: [&str; NQ] = [
    "heave (m)",
    "roll (rad)",
    "pitch (rad)",
    "wheel_fl (m)",
    "wheel_fr (m)",
    "wheel_rl (m)",
    "wheel_rr (m)",
];

/// The seven motions of a full car, each a pattern in the generalised coordinates.
pub const NAMES: [&str; NQ] = [
    "bounce",
    "pitch",
    "roll",
    "front wheel hop",
    "front wheel tramp",
    "rear wheel hop",
    "rear wheel tramp",
];

fn pattern(name: usize) -> VecQ {
    let mut p = VecQ::zeros();
    match name {
        0 => p[0] = 1.0,
        1 => p[2] = 1.0,
        2 => p[1] = 1.0,
        // Hop: both wheels of an axle in phase; tramp: in anti-phase.
        3..=6 => {
            let (left, right) = if name < 5 { (3, 4) } else { (5, 6) };
            p[left] = 1.0;
            p[right] = if name % 2 == 1 { 1.0 } else { -1.0 };
        }
        _ => unreachable!("seven named motions"),
    }
    p
}

/// One vibration mode of the linear 7-DOF model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Mode {
    /// The motion that dominates the mode: `heave`, `roll`, `pitch` or a wheel hop.
    pub name: &'static str,
    /// ω/2π of the undamped system.
    pub undamped_hz: f64,
    /// |λ|/2π of the damped system (for an overdamped pair, √(λ₁λ₂)/2π).
    pub natural_hz: f64,
    /// Im λ/2π (zero for an overdamped mode).
    pub damped_hz: f64,
    /// −Re λ/|λ| (for an overdamped pair −(λ₁+λ₂)/(2√(λ₁λ₂)), above one).
    pub damping_ratio: f64,
    /// Undamped shape in `COORDINATES`, scaled so that the coordinate holding the largest share
    /// of the mode's kinetic energy is +1.
    pub shape: [f64; NQ],
}

/// An eigen- or singular-value iteration that did not converge within
/// [`MAX_SOLVER_ITERATIONS`]: the model's matrices are not finite or are scaled beyond what f64
/// resolves (the vehicle limits keep a loaded file away from this).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the eigen-analysis of the linear model did not converge within {MAX_SOLVER_ITERATIONS} iterations (its matrices are not finite or badly scaled)")]
pub struct NotConverged;

/// The seven modes in order of undamped frequency. Requires symmetric M (positive definite) and K,
/// as [`Model::new`] builds them.
pub fn modes(model: &Model) -> Result<Vec<Mode>, NotConverged> {
    let undamped = undamped_modes(model)?;
    let names = name_modes(model, &undamped);
    let damped = match_damped(model, &undamped)?;
    let mut modes: Vec<Mode> = (0..NQ)
        .map(|j| {
            let (omega, shape) = &undamped[j];
            let (natural, damped, ratio) = damped[j];
            let energy = kinetic_shares(model, shape);
            let dominant = (0..NQ)
                .max_by(|&a, &b| energy[a].total_cmp(&energy[b]))
                .expect("NQ > 0");
            let scale = shape[dominant];
            Mode {
                name: NAMES[names[j]],
                undamped_hz: omega / (2.0 * PI),
                natural_hz: natural / (2.0 * PI),
                damped_hz: damped / (2.0 * PI),
                damping_ratio: ratio,
                shape: std::array::from_fn(|i| shape[i] / scale),
            }
        })
        .collect();
    modes.sort_by(|a, b| a.undamped_hz.total_cmp(&b.undamped_hz));
    Ok(modes)
}

/// The eigenvalues of a state matrix (real Schur form, so conjugate pairs come exactly and real
/// eigenvalues with Im = 0), or [`NotConverged`] instead of iterating forever.
pub fn eigenvalues(a: &MatX) -> Result<SVector<Complex<f64>, NX>, NotConverged> {
    if !a.iter().all(|v| v.is_finite()) {
        return Err(NotConverged);
    }
    Schur::try_new(*a, f64::EPSILON, MAX_SOLVER_ITERATIONS)
        .map(|s| s.complex_eigenvalues())
        .ok_or(NotConverged)
}

/// The fastest rate of the linear model, max |λ|/2π over the state matrix's eigenvalues, Hz: a
/// step must sample it above its Nyquist rate.
pub(crate) fn fastest_hz(model: &Model) -> Result<f64, NotConverged> {
    Ok(eigenvalues(&StateSpace::new(model).a)?
        .iter()
        .map(|l| l.norm() / (2.0 * PI))
        .fold(0.0, f64::max))
}

/// The rule a time step obeys for a car: the model's fastest mode ([`fastest_hz`]) must lie below
/// the Nyquist frequency of the step, 1/(2·dt). Above it no build samples the motion, the explicit
/// builds diverge and any comparison is of aliases.
pub(crate) fn check_step(model: &Model, dt: f64) -> Result<(), StepError> {
    let nyquist = 0.5 / dt;
    let fastest = fastest_hz(model)?;
    if fastest >= nyquist {
        return Err(StepError::AboveNyquist {
            fastest,
            dt,
            nyquist,
        });
    }
    Ok(())
}

/// A time step no build can take for a car.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub(crate) enum StepError {
    #[error(
        "the fastest mode is {fastest:.4e} Hz, at or above the Nyquist frequency of a {dt} s \
         step ({nyquist:.4e} Hz): use a smaller step or a softer car"
    )]
    AboveNyquist { fastest: f64, dt: f64, nyquist: f64 },
    #[error("{0}")]
    Modes(#[from] NotConverged),
}

/// (ω, φ) with φ M-normalised.
fn undamped_modes(model: &Model) -> Result<Vec<(f64, VecQ)>, NotConverged> {
    let l = model.mass.cholesky().ok_or(NotConverged)?.l();
    let l_inv = l.try_inverse().ok_or(NotConverged)?;
    let symmetric: MatQ = l_inv * model.stiffness * l_inv.transpose();
    if !symmetric.iter().all(|v| v.is_finite()) {
        return Err(NotConverged);
    }
    let eigen = SymmetricEigen::try_new(
        (symmetric + symmetric.transpose()) / 2.0,
        f64::EPSILON,
        MAX_SOLVER_ITERATIONS,
    )
    .ok_or(NotConverged)?;
    Ok((0..NQ)
        .map(|j| {
            let omega = eigen.eigenvalues[j].max(0.0).sqrt();
            (omega, l_inv.transpose() * eigen.eigenvectors.column(j))
        })
        .collect())
}

fn kinetic_shares(model: &Model, shape: &VecQ) -> [f64; NQ] {
    let total = (shape.transpose() * model.mass * shape)[0];
    std::array::from_fn(|i| {
        let mi: f64 = (0..NQ).map(|k| model.mass[(i, k)] * shape[k]).sum();
        shape[i] * mi / total
    })
}

/// For each undamped mode, the index into [`NAMES`]: the assignment that maximises the total share
/// of modal kinetic energy in the named patterns, (pᵀMφ)² / (pᵀMp · φᵀMφ).
fn name_modes(model: &Model, undamped: &[(f64, VecQ)]) -> Vec<usize> {
    let cost: Vec<Vec<f64>> = undamped
        .iter()
        .map(|(_, phi)| {
            (0..NQ)
                .map(|n| {
                    let p = pattern(n);
                    let pm = p.transpose() * model.mass;
                    let overlap = (pm * phi)[0];
                    -overlap * overlap / ((pm * p)[0] * (phi.transpose() * model.mass * phi)[0])
                })
                .collect()
        })
        .collect();
    assign(&cost)
}

/// (ωₙ, ω_d, ζ) of a damped mode.
type Damped = (f64, f64, f64);

/// The damped mode matched to each undamped one.
fn match_damped(model: &Model, undamped: &[(f64, VecQ)]) -> Result<Vec<Damped>, NotConverged> {
    let eigenvalues = eigenvalues(&StateSpace::new(model).a)?;
    let pairs: Vec<Complex<f64>> = eigenvalues.iter().copied().filter(|l| l.im > 0.0).collect();
    let reals: Vec<Complex<f64>> = eigenvalues
        .iter()
        .copied()
        .filter(|l| l.im == 0.0)
        .collect();
    let overlap = |l: &Complex<f64>| -> Result<Vec<f64>, NotConverged> {
        let v = quadratic_null_vector(model, *l).ok_or(NotConverged)?;
        let m = model.mass.map(Complex::from);
        let vmv = (v.adjoint() * m * v)[0].re;
        Ok(undamped
            .iter()
            .map(|(_, phi)| {
                let phi = phi.map(Complex::from);
                let o = (phi.transpose() * m * v)[0].norm_sqr();
                -o / ((phi.transpose() * m * phi)[0].re * vmv)
            })
            .collect())
    };
    let pair_cost: Vec<Vec<f64>> = pairs.iter().map(overlap).collect::<Result<_, _>>()?;
    let real_cost: Vec<Vec<f64>> = reals.iter().map(overlap).collect::<Result<_, _>>()?;
    let overdamped = reals.len() / 2;
    // Choose which undamped modes are overdamped (few, so every choice is tried), then assign the
    // complex pairs to the rest and the real eigenvalues two to each overdamped mode.
    let mut best: Option<(f64, Vec<Damped>)> = None;
    for subset in subsets(NQ, overdamped) {
        let rest: Vec<usize> = (0..NQ).filter(|j| !subset.contains(j)).collect();
        let pc: Vec<Vec<f64>> = pair_cost
            .iter()
            .map(|row| rest.iter().map(|&j| row[j]).collect())
            .collect();
        let slots: Vec<usize> = subset.iter().flat_map(|&j| [j, j]).collect();
        let rc: Vec<Vec<f64>> = real_cost
            .iter()
            .map(|row| slots.iter().map(|&j| row[j]).collect())
            .collect();
        let pa = assign(&pc);
        let ra = assign(&rc);
        let total: f64 = pa.iter().enumerate().map(|(i, &s)| pc[i][s]).sum::<f64>()
            + ra.iter().enumerate().map(|(i, &s)| rc[i][s]).sum::<f64>();
        if best.as_ref().is_some_and(|(b, _)| *b <= total) {
            continue;
        }
        let mut out = vec![(0.0, 0.0, 0.0); NQ];
        for (i, &s) in pa.iter().enumerate() {
            let l = pairs[i];
            out[rest[s]] = (l.norm(), l.im, -l.re / l.norm());
        }
        for &j in &subset {
            let roots: Vec<f64> = (0..reals.len())
                .filter(|&i| slots[ra[i]] == j)
                .map(|i| reals[i].re)
                .collect();
            let wn = (roots[0] * roots[1]).sqrt();
            out[j] = (wn, 0.0, -(roots[0] + roots[1]) / (2.0 * wn));
        }
        best = Some((total, out));
    }
    Ok(best.expect("at least one subset").1)
}

/// The q-part of the eigenvector for λ: the null vector of λ²M + λC + K, from its smallest
/// singular value. The state eigenvector of the first-order form is [q; λq]. None when the matrix
/// is not finite or the SVD does not converge within [`MAX_SOLVER_ITERATIONS`] (on a non-finite
/// matrix the unbounded SVD never returns).
pub(crate) fn quadratic_null_vector(
    model: &Model,
    l: Complex<f64>,
) -> Option<SMatrix<Complex<f64>, NQ, 1>> {
    let c = |m: &MatQ| m.map(Complex::from);
    let p = c(&model.mass) * (l * l) + c(&model.damping) * l + c(&model.stiffness);
    if !p.iter().all(|v| v.re.is_finite() && v.im.is_finite()) {
        return None;
    }
    let svd = SVD::try_new(p, false, true, f64::EPSILON, MAX_SOLVER_ITERATIONS)?;
    let v_t = svd.v_t.expect("requested");
    let smallest = (0..NQ)
        .min_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]))
        .expect("NQ > 0");
    Some(v_t.row(smallest).adjoint())
}

/// All k-element subsets of 0..n.
fn subsets(n: usize, k: usize) -> Vec<Vec<usize>> {
    if k == 0 {
        return vec![Vec::new()];
    }
    (k - 1..n)
        .flat_map(|last| {
            subsets(last, k - 1).into_iter().map(move |mut s| {
                s.push(last);
                s
            })
        })
        .collect()
}

/// Minimum-cost assignment of each row to a distinct column (rows ≤ columns), by the Hungarian
/// method with potentials, O(n²m). Returns the column of each row.
pub(crate) fn assign(cost: &[Vec<f64>]) -> Vec<usize> {
    let n = cost.len();
    if n == 0 {
        return Vec::new();
    }
    let m = cost[0].len();
    assert!(n <= m, "more rows than columns");
    // 1-based with a sentinel column 0, as the method is usually stated.
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; m + 1];
    let mut row_of = vec![0usize; m + 1];
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        row_of[0] = i;
        let mut j0 = 0;
        let mut min_to = vec![f64::INFINITY; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = row_of[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=m {
                if !used[j] {
                    let reduced = cost[i0 - 1][j - 1] - u[i0] - v[j];
                    if reduced < min_to[j] {
                        min_to[j] = reduced;
                        way[j] = j0;
                    }
                    if min_to[j] < delta {
                        delta = min_to[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[row_of[j]] += delta;
                    v[j] -= delta;
                } else {
                    min_to[j] -= delta;
                }
            }
            j0 = j1;
            if row_of[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            row_of[j0] = row_of[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut col_of = vec![0; n];
    for j in 1..=m {
        if row_of[j] > 0 {
            col_of[row_of[j] - 1] = j - 1;
        }
    }
    col_of
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assignment_is_optimal_where_greedy_is_not() {
        // Greedy takes (0,0) = 1 and is left with (1,1) = 10; the optimum is 2 + 3.
        let cost = vec![vec![1.0, 2.0], vec![3.0, 10.0]];
        assert_eq!(assign(&cost), vec![1, 0]);
    }

    /// A model holding infinity or NaN used to spin forever in the SVD of λ²M + λC + K (and in the
    /// Schur iteration); every solver now stops and says so.
    #[test]
    fn a_non_finite_model_is_an_error_not_a_spin() {
        let car = crate::vehicle::sedan();
        for bad in [f64::INFINITY, f64::NAN] {
            let mut model = Model::new(&car);
            model.stiffness[(0, 0)] = bad;
            model.damping[(0, 0)] = bad;
            assert_eq!(modes(&model), Err(NotConverged), "{bad}");
            assert!(quadratic_null_vector(&model, Complex::new(-1.0, 10.0)).is_none());
            assert_eq!(fastest_hz(&model), Err(NotConverged), "{bad}");
        }
        assert!(modes(&Model::new(&car)).is_ok());
    }

    #[test]
    fn subsets_are_all_the_combinations() {
        assert_eq!(subsets(4, 2).len(), 6);
        assert_eq!(subsets(7, 0), vec![Vec::<usize>::new()]);
    }
}

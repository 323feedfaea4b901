//! The multiply-add kernels and their one dispatch. Every stepper writes its step once, generic
//! over whether the multiply-add is fused ([`Advance`]); [`Simd::run`] runs the copy compiled for
//! AVX2 and FMA where the processor has them and the portable copy elsewhere. The two copies are
//! the same sums in the same order, differing only in the rounding of the fused multiply-add.

use super::discretisation::COLS;

/// A step written once over the multiply-add: FMA is true in the copy compiled for AVX2 and FMA.
pub(super) trait Advance {
    type Input;
    type Output;
    fn advance<const FMA: bool>(&mut self, input: Self::Input) -> Self::Output;
}

/// Which copy of the kernels this processor runs: detected once, when a stepper is built.
#[derive(Debug, Clone, Copy)]
pub(super) struct Simd {
    fma: bool,
}

impl Simd {
    pub(super) fn detect() -> Simd {
        #[cfg(target_arch = "x86_64")]
        let fma = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
        #[cfg(not(target_arch = "x86_64"))]
        let fma = false;
        Simd { fma }
    }

    /// One step of `kernel`, in the copy this processor runs.
    #[inline(always)]
    pub(super) fn run<A: Advance>(self, kernel: &mut A, input: A::Input) -> A::Output {
        #[cfg(target_arch = "x86_64")]
        if self.fma {
            // SAFETY: `fma` is true only when the CPU reports AVX2 and FMA.
            return unsafe { advance_avx2_fma(kernel, input) };
        }
        kernel.advance::<false>(input)
    }
}

/// The whole step compiled for AVX2 and FMA, so the copy holds the input bookkeeping as well as
/// the multiply-adds.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn advance_avx2_fma<A: Advance>(kernel: &mut A, input: A::Input) -> A::Output {
    kernel.advance::<true>(input)
}

/// y + a⊙x lane by lane, the multiply-add fused when FMA.
#[inline(always)]
pub(super) fn madd<const FMA: bool, const N: usize>(
    a: &[f64; N],
    x: &[f64; N],
    y: [f64; N],
) -> [f64; N] {
    let mut out = y;
    for r in 0..N {
        out[r] = if FMA {
            a[r].mul_add(x[r], y[r])
        } else {
            y[r] + a[r] * x[r]
        };
    }
    out
}

/// x_new = Σ_j p_j z_j in two interleaved accumulators, which halves the dependency chain of
/// multiply-adds through each output.
#[inline(always)]
pub(super) fn recurrence<const FMA: bool, const R: usize>(
    p: &[[f64; R]; COLS],
    z: &[f64; COLS],
) -> [f64; R] {
    let mut even = [0.0; R];
    let mut odd = [0.0; R];
    for j in (0..COLS).step_by(2) {
        even = madd::<FMA, R>(&p[j], &[z[j]; R], even);
        odd = madd::<FMA, R>(&p[j + 1], &[z[j + 1]; R], odd);
    }
    std::array::from_fn(|r| even[r] + odd[r])
}

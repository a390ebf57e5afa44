//! Four f64 lanes: the unit the membrane pass, the contact pairs and the
//! contraction are written in, a ring being whole chunks of them (24
//! particles: 6).
//!
//! Two builds of one interface, picked with the step's build
//! ([`super::integrator`]'s `multiversion` dispatch): [`Avx2`], one
//! `__m256d` (std::arch), in the AVX2 build; [`Scalar`], a plain array, in
//! the baseline x86-64 build and on other machines. Every operation is one
//! IEEE operation per lane (no fused multiply-add), so both give the same
//! bits. Why std::arch and not a crate: `wide` picks its width when it is
//! compiled (SSE2 inside our AVX2 build), `pulp` brings a second dispatch;
//! LLVM's own vectorizer does not turn the kernels' lane-wise maxima and
//! sums into vectors.

/// Four f64 lanes and the operations the kernels use, each lane on its own.
pub(super) trait Lanes: Copy {
    fn splat(x: f64) -> Self;
    fn load(a: &[f64; 4]) -> Self;
    fn store(self, a: &mut [f64; 4]);
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    fn div(self, o: Self) -> Self;
    fn sqrt(self) -> Self;
    /// `if self > o { self } else { o }`: a running maximum `o` that skips NaN.
    fn max_of(self, o: Self) -> Self;
    /// All bits set where `self < o`, clear elsewhere.
    fn lt(self, o: Self) -> Self;
    /// Bitwise and (with a mask of [`Lanes::lt`]: the lanes it keeps, +0.0 elsewhere).
    fn and(self, o: Self) -> Self;
    /// The largest lane, of lanes none of which is NaN (as running maxima
    /// from [`Lanes::max_of`] are): any order gives it.
    fn max_lane(self) -> f64;
}

/// The baseline build's lanes: a plain array, one scalar operation a lane.
#[derive(Clone, Copy, Debug)]
pub(super) struct Scalar([f64; 4]);

impl Scalar {
    #[inline(always)]
    fn map(self, o: Scalar, f: impl Fn(f64, f64) -> f64) -> Scalar {
        Scalar(std::array::from_fn(|l| f(self.0[l], o.0[l])))
    }
}

impl Lanes for Scalar {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Scalar([x; 4])
    }
    #[inline(always)]
    fn load(a: &[f64; 4]) -> Self {
        Scalar(*a)
    }
    #[inline(always)]
    fn store(self, a: &mut [f64; 4]) {
        *a = self.0;
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.map(o, |a, b| a + b)
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.map(o, |a, b| a - b)
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self.map(o, |a, b| a * b)
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self.map(o, |a, b| a / b)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Scalar(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn max_of(self, o: Self) -> Self {
        self.map(o, |a, b| if a > b { a } else { b })
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Self {
        self.map(o, |a, b| f64::from_bits(if a < b { u64::MAX } else { 0 }))
    }
    #[inline(always)]
    fn and(self, o: Self) -> Self {
        self.map(o, |a, b| f64::from_bits(a.to_bits() & b.to_bits()))
    }
    #[inline(always)]
    fn max_lane(self) -> f64 {
        let [a, b, c, d] = self.0;
        let (ab, cd) = (if a > b { a } else { b }, if c > d { c } else { d });
        if ab > cd {
            ab
        } else {
            cd
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub(super) use avx2::Avx2;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::Lanes;
    use std::arch::x86_64::*;

    /// The AVX2 build's lanes: one `__m256d`. Only the AVX2 build of the
    /// step, which `multiversion` runs on a machine it found AVX2 on, makes
    /// or uses values of it; each intrinsic below relies on that.
    #[derive(Clone, Copy, Debug)]
    pub struct Avx2(__m256d);

    impl Lanes for Avx2 {
        #[inline(always)]
        fn splat(x: f64) -> Self {
            // SAFETY: AVX is available (the type's doc).
            Avx2(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn load(a: &[f64; 4]) -> Self {
            // SAFETY: AVX is available; `a` is four readable f64s (unaligned load).
            Avx2(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn store(self, a: &mut [f64; 4]) {
            // SAFETY: AVX is available; `a` is four writable f64s (unaligned store).
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            // SAFETY: AVX is available (the type's doc).
            Avx2(unsafe { _mm256_add_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            // SAFETY: AVX is available (the type's doc).
            Avx2(unsafe { _mm256_sub_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            // SAFETY: AVX is available (the type's doc).
            Avx2(unsafe { _mm256_mul_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn div(self, o: Self) -> Self {
            // SAFETY: AVX is available (the type's doc).
            Avx2(unsafe { _mm256_div_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: AVX is available (the type's doc).
            Avx2(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn max_of(self, o: Self) -> Self {
            // vmaxpd a, b is `a > b ? a : b` lane by lane (b when either is NaN).
            // SAFETY: AVX is available (the type's doc).
            Avx2(unsafe { _mm256_max_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn lt(self, o: Self) -> Self {
            // SAFETY: AVX is available (the type's doc).
            Avx2(unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn and(self, o: Self) -> Self {
            // SAFETY: AVX is available (the type's doc).
            Avx2(unsafe { _mm256_and_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn max_lane(self) -> f64 {
            // SAFETY: AVX is available (the type's doc); the rest is SSE2.
            unsafe {
                let halves = _mm_max_pd(_mm256_castpd256_pd128(self.0), _mm256_extractf128_pd::<1>(self.0));
                _mm_cvtsd_f64(_mm_max_sd(halves, _mm_unpackhi_pd(halves, halves)))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Lanes, Scalar};

    /// Both builds' lanes give the same bits on values where the
    /// operations' edge cases live (signed zeros, NaN, infinities).
    #[test]
    fn avx2_and_scalar_lanes_agree_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            use super::Avx2;
            let values = [0.0, -0.0, 1.5, -2.25, f64::NAN, f64::INFINITY, -f64::INFINITY, 1e-310, 3.0];
            let bits = |a: [f64; 4]| a.map(f64::to_bits);
            for (i, &a) in values.iter().enumerate() {
                for &b in &values[i..] {
                    let (x, y) = ([a, b, -a, b * 0.5], [b, a, a, -b]);
                    type Op<V> = fn(V, V) -> V;
                    let ops: [(Op<Scalar>, Op<Avx2>); 8] = [
                        (Scalar::add, Avx2::add),
                        (Scalar::sub, Avx2::sub),
                        (Scalar::mul, Avx2::mul),
                        (Scalar::div, Avx2::div),
                        (Scalar::max_of, Avx2::max_of),
                        (Scalar::lt, Avx2::lt),
                        (Scalar::and, Avx2::and),
                        (|a, _| a.sqrt(), |a, _| a.sqrt()),
                    ];
                    for (s, v) in ops {
                        let (mut p, mut q) = ([0.0; 4], [0.0; 4]);
                        s(Scalar::load(&x), Scalar::load(&y)).store(&mut p);
                        v(Avx2::load(&x), Avx2::load(&y)).store(&mut q);
                        let nan_or_same = p
                            .iter()
                            .zip(&q)
                            .all(|(p, q)| p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()));
                        assert!(nan_or_same, "{x:?} {y:?}: {:?} vs {:?}", bits(p), bits(q));
                    }
                    if x.iter().all(|v| !v.is_nan()) {
                        let (p, q) = (Scalar::load(&x).max_lane(), Avx2::load(&x).max_lane());
                        assert_eq!(p.to_bits(), q.to_bits(), "{x:?}");
                    }
                }
            }
        }
    }
}

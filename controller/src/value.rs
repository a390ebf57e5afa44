//! The number type a Q-table holds: one trait, so one learning rule serves
//! the fixed-point learner (target) and the float reference learners (host).

use fixed::types::extra::{LeEqU16, LeEqU32};
use fixed::{FixedI16, FixedI32};

/// The default fixed-point format of the controller: signed, 8 integer bits
/// (sign included) and 24 fractional bits.
///
/// Why I8F24, not I16F16:
/// - Rewards are the bolus's axial step dz, 1e-4 .. 5e-2 per step, of
///   either sign. I8F24's LSB is 2^-24 = 6.0e-8, so the smallest reward is
///   ~1700 LSB and `alpha * r` with alpha = 0.1 is still ~170 LSB. With
///   I16F16 (LSB 1.5e-5) the smallest reward is 6.5 LSB and `alpha * r` for
///   alpha = 0.1 rounds to zero, so small rewards would never be learnt.
/// - Range: Q stays below r_max / (1 - gamma) = 0.05 / 0.01 = 5 for gamma up
///   to 0.99; I8F24 holds +-128, a 25x margin (a transient dz 25x larger than
///   expected still fits; beyond that arithmetic saturates, never wraps).
///   I16F16's +-32768 range is wasted on these magnitudes.
/// - alpha and gamma (0.8, 0.9, 0.99) are stored to 6e-8.
///
/// A multiply is one `smull` + shift on a Cortex-M3/M4 either way.
pub type DefaultFixed = fixed::types::I8F24;

pub use fixed::types::{I16F16, I4F12, I8F24};

/// What the Q-learning rule needs of a number.
///
/// For the fixed types every operation saturates at the range ends instead
/// of wrapping, and multiplication rounds to nearest (the `fixed` crate's
/// own multiply truncates, which biases every update downwards by up to one
/// LSB; rounding keeps the fixed learner within one LSB of the exact rule).
/// The float impls are the host's reference learners and assume no NaN.
pub trait QValue: Copy + PartialOrd {
    /// Zero: the value of an untried action.
    const ZERO: Self;
    /// One: the discount of an empty segment (gamma^0).
    const ONE: Self;
    /// The raw representation (two's-complement bits for fixed types, IEEE
    /// bits for floats), as written into an exported `q_table.rs`.
    type Bits: Copy;

    /// `self + rhs`, saturating for fixed types.
    fn add(self, rhs: Self) -> Self;
    /// `self - rhs`, saturating for fixed types.
    fn sub(self, rhs: Self) -> Self;
    /// `self * rhs`, rounded to nearest and saturating for fixed types.
    fn mul(self, rhs: Self) -> Self;
    /// Nearest value, saturating at the range ends (NaN gives zero). Host
    /// side: on a target without FPU this pulls in soft-float code.
    fn from_f64(x: f64) -> Self;
    /// The value as `f64` (exact for every type here).
    fn to_f64(self) -> f64;
    /// The raw representation.
    fn to_bits(self) -> Self::Bits;
    /// `num / den` (`den` 0 counts as 1), truncated towards zero and
    /// saturating for fixed types: integer division only, so a learning rate
    /// needs no float on target.
    fn ratio(num: u16, den: u32) -> Self;
}

/// The float types: plain IEEE arithmetic (the reference learners).
macro_rules! float_value {
    ($t:ty, $bits:ty) => {
        impl QValue for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            type Bits = $bits;
            fn add(self, rhs: Self) -> Self {
                self + rhs
            }
            fn sub(self, rhs: Self) -> Self {
                self - rhs
            }
            fn mul(self, rhs: Self) -> Self {
                self * rhs
            }
            #[allow(clippy::cast_possible_truncation)]
            fn from_f64(x: f64) -> Self {
                x as $t
            }
            fn to_f64(self) -> f64 {
                f64::from(self)
            }
            fn to_bits(self) -> $bits {
                <$t>::to_bits(self)
            }
            #[allow(clippy::cast_possible_truncation)]
            fn ratio(num: u16, den: u32) -> Self {
                (f64::from(num) / f64::from(den.max(1))) as $t
            }
        }
    };
}

float_value!(f64, u64);
float_value!(f32, u32);

/// Implements [`QValue`] for a signed fixed family on `$bits`, multiplying
/// in `$wide` (which holds any product of two `$bits` plus the rounding half).
macro_rules! impl_fixed {
    ($Fixed:ident, $Le:ident, $bits:ty, $wide:ty) => {
        impl<Frac: $Le> QValue for $Fixed<Frac> {
            const ZERO: Self = $Fixed::ZERO;
            // Saturated to MAX in formats without an integer bit (never used by the controller).
            const ONE: Self = match <$Fixed<Frac> as fixed::traits::Fixed>::TRY_ONE {
                Some(one) => one,
                None => $Fixed::MAX,
            };
            type Bits = $bits;
            fn add(self, rhs: Self) -> Self {
                self.saturating_add(rhs)
            }
            fn sub(self, rhs: Self) -> Self {
                self.saturating_sub(rhs)
            }
            fn mul(self, rhs: Self) -> Self {
                let frac = Frac::U32;
                let product = <$wide>::from(self.to_bits()) * <$wide>::from(rhs.to_bits());
                let half = if frac == 0 { 0 } else { 1 << (frac - 1) };
                let rounded = (product + half) >> frac;
                let clamped = rounded.clamp(<$wide>::from(<$bits>::MIN), <$wide>::from(<$bits>::MAX));
                // In range after the clamp, so the narrowing is exact.
                Self::from_bits(clamped as $bits)
            }
            fn from_f64(x: f64) -> Self {
                if x.is_nan() {
                    Self::ZERO
                } else {
                    Self::saturating_from_num(x)
                }
            }
            fn to_f64(self) -> f64 {
                self.to_num::<f64>()
            }
            fn to_bits(self) -> $bits {
                $Fixed::to_bits(self)
            }
            fn ratio(num: u16, den: u32) -> Self {
                let (frac, den) = (Frac::U32, den.max(1));
                // num < 2^16, so `num << frac` fits 32 bits for frac <= 16 and for
                // num < 2^(32-frac): a hardware 32-bit division (I8F24: num < 256).
                let bits = if u64::from(num) < 1u64 << 32u32.saturating_sub(frac) {
                    u64::from((u32::from(num) << frac) / den)
                } else {
                    (u64::from(num) << frac) / u64::from(den)
                };
                Self::from_bits(<$bits>::try_from(bits).unwrap_or(<$bits>::MAX))
            }
        }
    };
}

impl_fixed!(FixedI32, LeEqU32, i32, i64);
impl_fixed!(FixedI16, LeEqU16, i16, i32);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratio_is_the_truncated_quotient() {
        assert_eq!(I8F24::ratio(100, 100), I8F24::ONE);
        assert_eq!(I8F24::ratio(100, 300).to_bits(), (100u32 << 24) as i32 / 300);
        assert_eq!(I8F24::ratio(100, 0), I8F24::from_num(100));
        assert_eq!(I16F16::ratio(60000, 3).to_bits(), 20000 << 16);
        assert_eq!(I4F12::ratio(1000, 1), I4F12::MAX, "saturates");
        assert_eq!(f64::ratio(1, 3), 1.0 / 3.0);
        for n in [0u32, 1, 7, 99, 1000, 65535] {
            let (fixed, float) = (I8F24::ratio(100, 100 + n).to_f64(), 100.0 / f64::from(100 + n));
            assert!((0.0..2f64.powi(-24)).contains(&(float - fixed)), "{n}: {fixed} vs {float}");
        }
    }

    #[test]
    fn fixed_multiply_rounds_to_nearest() {
        let lsb = I8F24::DELTA;
        // 0.5 LSB * 1 rounds up; 0.25 LSB rounds down; products keep the sign.
        let half = I8F24::from_num(0.5);
        assert_eq!(QValue::mul(lsb, half), lsb); // exact 0.5 LSB: half up
        assert_eq!(QValue::mul(lsb, I8F24::from_num(0.25)), I8F24::ZERO);
        assert_eq!(QValue::mul(-lsb, I8F24::from_num(0.75)), -lsb);
        let x = I8F24::from_num(1.234567);
        let y = I8F24::from_num(-0.9);
        let exact = x.to_num::<f64>() * y.to_num::<f64>();
        let got = QValue::mul(x, y).to_num::<f64>();
        assert!((got - exact).abs() <= 0.5 * lsb.to_num::<f64>());
    }

    #[test]
    fn fixed_arithmetic_saturates_instead_of_wrapping() {
        let big = I8F24::MAX;
        assert_eq!(QValue::add(big, I8F24::ONE), I8F24::MAX);
        assert_eq!(QValue::sub(I8F24::MIN, I8F24::ONE), I8F24::MIN);
        assert_eq!(QValue::mul(big, big), I8F24::MAX);
        assert_eq!(QValue::mul(big, I8F24::MIN), I8F24::MIN);
        assert_eq!(QValue::mul(I4F12::MAX, I4F12::from_num(-7)), I4F12::MIN);
        assert_eq!(QValue::add(I4F12::MAX, I4F12::MAX), I4F12::MAX);
        assert_eq!(I8F24::from_f64(1e9), I8F24::MAX);
        assert_eq!(I8F24::from_f64(-1e9), I8F24::MIN);
        assert_eq!(I8F24::from_f64(f64::NAN), I8F24::ZERO);
    }
}

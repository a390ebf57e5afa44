//! The number type a Q-table holds: one trait, so one learning rule serves
//! the fixed-point learner (target) and the float reference learners (host).

use crate::visit_rate::{tabulated_ratio_i16, tabulated_ratio_i32};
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
    /// The next representable value above (one LSB for fixed types, saturating at the top; the
    /// next float): what breaks a tie when a row's greedy action is set ([`crate::QTable::promote`]).
    fn next_up(self) -> Self;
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
            fn next_up(self) -> Self {
                <$t>::next_up(self)
            }
        }
    };
}

float_value!(f64, u64);
float_value!(f32, u32);

/// The halves of an `i32`: `a = high 2^16 + low`, `high` in [-2^15, 2^15)
/// and `low` in [0, 2^16).
#[inline(always)]
#[allow(clippy::cast_sign_loss)]
const fn halves(a: i32) -> (i32, u32) {
    (a >> 16, (a & 0xFFFF) as u32)
}

/// `a * b`, exact, from four 16 x 16-bit partial products that each fit 32
/// bits: the Cortex-M0 has no 32 x 32 -> 64 multiply, so an `i64` product
/// there is a library call (`__aeabi_lmul`, a 64 x 64 multiply) while these
/// are four `muls`. Bit for bit the `i64` product.
#[inline(always)]
#[allow(clippy::cast_possible_wrap)]
const fn split_mul(a: i32, b: i32) -> i64 {
    let ((ah, al), (bh, bl)) = (halves(a), halves(b));
    // |ah bh| <= 2^30; ah bl and al bh lie in [-2^15 (2^16 - 1), (2^15 - 1)(2^16 - 1)],
    // inside i32; al bl < 2^32 fits u32. Their sum is the product, inside i64.
    let high = (ah * bh) as i64;
    let cross = (ah * bl as i32) as i64 + (al as i32 * bh) as i64;
    let low = (al * bl) as i64;
    (high << 32) + (cross << 16) + low
}

/// `(a b + 2^(frac-1)) >> frac` (the product rounded to nearest, ties up,
/// before saturation; frac <= 32) with a 64-bit multiply.
#[inline(always)]
fn rounded_product_wide(a: i32, b: i32, frac: u32) -> i64 {
    let half = if frac == 0 { 0 } else { 1i64 << (frac - 1) };
    (i64::from(a) * i64::from(b) + half) >> frac
}

/// [`rounded_product_wide`] from the four partial products of [`split_mul`],
/// bit for bit. For frac >= 17 (I8F24: 24) it skips the low 16 bits of the
/// product: with `p = 2^16 q + r`, `0 <= r < 2^16`, the rounding half
/// `2^(frac-1)` is a multiple of 2^16, so `(p + half) >> frac` is
/// `(q + 2^(frac-17)) >> (frac - 16)`, and `q = ah bh 2^16 + cross + (al bl >> 16)`
/// needs fewer 64-bit additions than `p`.
#[inline(always)]
#[allow(clippy::cast_possible_wrap)]
const fn rounded_product_split(a: i32, b: i32, frac: u32) -> i64 {
    if frac < 17 {
        let half = if frac == 0 { 0 } else { 1i64 << (frac - 1) };
        return (split_mul(a, b) + half) >> frac;
    }
    let ((ah, al), (bh, bl)) = (halves(a), halves(b));
    let high = (ah * bh) as i64;
    let cross = (ah * bl as i32) as i64 + (al as i32 * bh) as i64;
    // (al bl >> 16) < 2^16 and 2^(frac-17) <= 2^15: the sum fits u32.
    let low = ((al * bl) >> 16) + (1 << (frac - 17));
    ((high << 16) + cross + low as i64) >> (frac - 16)
}

/// [`rounded_product_wide`] in 32-bit arithmetic for operands of magnitude
/// at most 2^frac (at most 1 in the fixed format: a discount, gamma, alpha,
/// a step's reward), frac even and at most 28; `None` for other operands.
/// With halves of `s = frac / 2` bits (`a = a1 2^s + a0`), every partial
/// product and the cross sum stay below 2^(frac+1), `(p + 2^(frac-1)) >>
/// frac` is `a1 b1 + ((a1 b0 + a0 b1 + ((a0 b0 + 2^(frac-1)) >> s)) >> s)`,
/// and the result, at most 2^frac + 1, needs no saturation.
#[inline(always)]
#[allow(clippy::cast_sign_loss)]
const fn rounded_product_small(a: i32, b: i32, frac: u32) -> Option<i32> {
    if !frac.is_multiple_of(2) || frac > 28 {
        return None;
    }
    let bound = 1u32 << frac;
    // x in [-2^frac, 2^frac] iff x + 2^frac in [0, 2^(frac+1)], as unsigned.
    if (a as u32).wrapping_add(bound) > 2 * bound || (b as u32).wrapping_add(bound) > 2 * bound {
        return None;
    }
    let s = frac / 2;
    let low = (1 << s) - 1;
    let (a1, a0, b1, b0) = (a >> s, a & low, b >> s, b & low);
    let half = if frac == 0 { 0 } else { 1 << (frac - 1) };
    let cross = a1 * b0 + a0 * b1;
    Some(a1 * b1 + ((cross + ((a0 * b0 + half) >> s)) >> s))
}

/// The product of two `i32` values in 32-bit arithmetic where that is
/// cheaper and the operands allow ([`rounded_product_small`] on the
/// Cortex-M0), else `None`.
#[inline(always)]
fn small_product_i32(a: i32, b: i32, frac: u32) -> Option<i32> {
    if NO_LONG_ARITHMETIC {
        rounded_product_small(a, b, frac)
    } else {
        None
    }
}

/// The rounded product of two `i32` values: one `smull` where the core has a
/// long multiply, [`rounded_product_split`] on the Cortex-M0 (and any other
/// Arm core without Thumb-2).
#[inline(always)]
fn rounded_product_i32(a: i32, b: i32, frac: u32) -> i64 {
    if NO_LONG_ARITHMETIC {
        rounded_product_split(a, b, frac)
    } else {
        rounded_product_wide(a, b, frac)
    }
}

/// 16-bit products always fit 32 bits: no separate small path.
#[inline(always)]
fn small_product_i16(_a: i16, _b: i16, _frac: u32) -> Option<i16> {
    None
}

/// The rounded product of two `i16` values (32-bit `muls` on every core;
/// frac <= 16).
#[inline(always)]
fn rounded_product_i16(a: i16, b: i16, frac: u32) -> i32 {
    let half = if frac == 0 { 0 } else { 1i32 << (frac - 1) };
    (i32::from(a) * i32::from(b) + half) >> frac
}

/// Whether the core has no hardware divide and no long multiply (Cortex-M0,
/// thumbv6m; any Arm core without Thumb-2): there a 64-bit product and a
/// 32-bit division are library calls, so the fixed learner takes the paths
/// below instead. They give the same bits, so nothing else changes.
const NO_LONG_ARITHMETIC: bool = cfg!(all(target_arch = "arm", not(target_feature = "thumb2")));

/// Implements [`QValue`] for a signed fixed family on `$bits`: a product is
/// `$small_product` where that applies, else `$rounded_product` into `$wide`
/// (which holds any product of two `$bits` plus the rounding half), then
/// saturated; a ratio is `$tabulated_ratio` where that applies, else divided.
macro_rules! impl_fixed {
    ($Fixed:ident, $Le:ident, $bits:ty, $wide:ty, $small_product:ident, $rounded_product:ident, $tabulated_ratio:ident) => {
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
            // Inlined on the Cortex-M0, where the call's prologue and epilogue were a
            // fifth of the multiply (~10 instructions a learning step).
            #[cfg_attr(all(target_arch = "arm", not(target_feature = "thumb2")), inline(always))]
            fn mul(self, rhs: Self) -> Self {
                let (a, b) = (self.to_bits(), rhs.to_bits());
                if let Some(bits) = $small_product(a, b, Frac::U32) {
                    return Self::from_bits(bits);
                }
                let rounded = $rounded_product(a, b, Frac::U32);
                // In range iff narrowing keeps the value (on a 32-bit core: the high
                // word is the low word's sign), else saturated by sign.
                #[allow(clippy::cast_possible_truncation)]
                let narrow = rounded as $bits;
                Self::from_bits(if <$wide>::from(narrow) == rounded {
                    narrow
                } else if rounded < 0 {
                    <$bits>::MIN
                } else {
                    <$bits>::MAX
                })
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
                if NO_LONG_ARITHMETIC {
                    if let Some(bits) = $tabulated_ratio::<Frac>(num, den) {
                        return Self::from_bits(bits);
                    }
                }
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
            fn next_up(self) -> Self {
                Self::from_bits(self.to_bits().saturating_add(1))
            }
        }
    };
}

impl_fixed!(FixedI32, LeEqU32, i32, i64, small_product_i32, rounded_product_i32, tabulated_ratio_i32);
impl_fixed!(FixedI16, LeEqU16, i16, i32, small_product_i16, rounded_product_i16, tabulated_ratio_i16);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::visit_rate::{VisitRates, VISIT_HALF_LIFE, VISIT_RATE_TABLE_LEN};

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

    /// Operands at every carry edge of the 16-bit halves.
    const EDGES: [i32; 16] = [
        0,
        1,
        -1,
        0xFFFF,
        0x1_0000,
        0x1_0001,
        -0xFFFF,
        -0x1_0000,
        -0x1_0001,
        0x7FFF_FFFF,
        -0x7FFF_FFFF,
        i32::MIN,
        0x00FF_FFFF,
        0x0100_0000,
        -0x0100_0000,
        0x5A5A_A5A5,
    ];

    #[test]
    fn split_multiply_is_the_wide_product_at_the_edges() {
        for a in EDGES {
            for b in EDGES {
                assert_eq!(split_mul(a, b), i64::from(a) * i64::from(b), "{a:#x} * {b:#x}");
                for frac in 0..=32 {
                    let (split, wide) = (rounded_product_split(a, b, frac), rounded_product_wide(a, b, frac));
                    assert_eq!(split, wide, "{a:#x} * {b:#x} >> {frac}");
                    if let Some(small) = rounded_product_small(a, b, frac) {
                        assert_eq!(i64::from(small), wide, "{a:#x} * {b:#x} >> {frac} (small)");
                    }
                }
            }
        }
    }

    #[test]
    fn small_rounded_product_at_its_bounds() {
        for frac in (0..=28).step_by(2) {
            let one = 1i32 << frac;
            let edges =
                [0, 1, -1, one, -one, one - 1, 1 - one, one / 2, -one / 2, one / 3, (one / 3) * 2 + 1];
            for a in edges {
                for b in edges {
                    let want = rounded_product_wide(a, b, frac);
                    assert_eq!(
                        rounded_product_small(a, b, frac).map(i64::from),
                        Some(want),
                        "{a} * {b} >> {frac}"
                    );
                }
                assert_eq!(rounded_product_small(a, one + 1, frac), None, "{frac}");
                assert_eq!(rounded_product_small(-one - 1, a, frac), None, "{frac}");
            }
        }
        assert_eq!(rounded_product_small(1, 1, 23), None, "odd frac");
        assert_eq!(rounded_product_small(1, 1, 30), None, "frac > 28");
    }

    proptest::proptest! {
        #[test]
        fn split_multiply_is_the_wide_product(a in proptest::num::i32::ANY, b in proptest::num::i32::ANY) {
            proptest::prop_assert_eq!(split_mul(a, b), i64::from(a) * i64::from(b));
        }

        /// Operands of magnitude up to 2^frac (and a little beyond, where it must decline).
        #[test]
        fn small_rounded_product_is_the_wide_one(
            a in -(1i32 << 24) - 2..=(1 << 24) + 2,
            b in -(1i32 << 24) - 2..=(1 << 24) + 2,
            half_frac in 0u32..=14,
        ) {
            for frac in [24, 2 * half_frac] {
                let (fa, fb) = (a >> (24 - frac.min(24)), b >> (24 - frac.min(24)));
                for (x, y) in [(a, b), (fa, fb), (fa.saturating_mul(2), fb)] {
                    let bound = 1i64 << frac;
                    let inside = i64::from(x).abs() <= bound && i64::from(y).abs() <= bound;
                    let got = rounded_product_small(x, y, frac);
                    if frac <= 28 && inside {
                        proptest::prop_assert_eq!(got.map(i64::from), Some(rounded_product_wide(x, y, frac)));
                    } else {
                        proptest::prop_assert_eq!(got, None);
                    }
                }
            }
        }

        /// The I8F24 case on operands of the controller's magnitudes (|x| < 2^26) and any.
        #[test]
        fn split_rounded_product_is_the_wide_one(
            a in -(1i32 << 26)..(1 << 26),
            b in proptest::num::i32::ANY,
            frac in 0u32..=32,
        ) {
            proptest::prop_assert_eq!(rounded_product_split(a, b, 24), rounded_product_wide(a, b, 24));
            proptest::prop_assert_eq!(rounded_product_split(b, a, frac), rounded_product_wide(b, a, frac));
        }
    }

    /// The table path is the division path, entry for entry, and ends where the table does.
    #[test]
    fn tabulated_visit_rates_are_the_quotients() {
        use fixed::types::extra::{U16, U24, U30};
        let c = VISIT_HALF_LIFE;
        for den in 0..u32::from(c) + VISIT_RATE_TABLE_LEN as u32 + 3 {
            let n = den.checked_sub(u32::from(c)).map(|n| n as usize);
            let tabulated = n.is_some_and(|n| n < VISIT_RATE_TABLE_LEN);
            for (got, want) in [
                (tabulated_ratio_i32::<U24>(c, den), I8F24::ratio(c, den).to_bits()),
                (tabulated_ratio_i32::<U16>(c, den), I16F16::ratio(c, den).to_bits()),
                (tabulated_ratio_i32::<U30>(c, den), FixedI32::<U30>::ratio(c, den).to_bits()),
            ] {
                assert_eq!(got, tabulated.then_some(want), "{c} / {den}");
            }
            assert_eq!(tabulated_ratio_i32::<U24>(c + 1, den), None);
        }
        assert_eq!(VisitRates::<I8F24>::BITS[0], 1 << 24);
        assert_eq!(VisitRates::<I8F24>::BITS[1], (100 << 24) / 101);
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

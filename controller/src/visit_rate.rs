//! The per-entry learning rate of [`crate::Rate::Visits`], `C / (C + n)`:
//! its constant, and its table for cores without a divide. Apart from
//! `value` (which divides with it) and `settings` (which names it), so
//! neither imports the other for it.

use fixed::types::extra::{LeEqU16, LeEqU32};
use fixed::FixedI32;

/// `C` of [`crate::Rate::Visits`]: after `C` updates an entry's rate is 1/2.
pub const VISIT_HALF_LIFE: u16 = 100;

/// Visit counts `n` whose learning rate `C / (C + n)` ([`VISIT_HALF_LIFE`] =
/// C, the one ratio the learner divides for) is tabulated for cores without
/// a divide: a division there is a shift-subtract loop of ~120 instructions,
/// a table entry one load. 256 entries, 1 KiB of flash, only in such builds.
pub(crate) const VISIT_RATE_TABLE_LEN: usize = 256;

/// `ratio(C, C + n)` as I8F24-family bits (`frac` fractional bits), for
/// `n < VISIT_RATE_TABLE_LEN`: the division done at compile time.
const fn visit_rate_bits(frac: u32) -> [i32; VISIT_RATE_TABLE_LEN] {
    let mut table = [0i32; VISIT_RATE_TABLE_LEN];
    let mut rest: &mut [i32] = &mut table;
    let mut n = 0u64;
    while let [slot, more @ ..] = rest {
        let q = ((VISIT_HALF_LIFE as u64) << frac) / (VISIT_HALF_LIFE as u64 + n);
        *slot = if q > i32::MAX as u64 { i32::MAX } else { q as i32 };
        n += 1;
        rest = more;
    }
    table
}

/// The table of [`visit_rate_bits`] per fixed format.
pub(crate) struct VisitRates<F>(core::marker::PhantomData<F>);

impl<Frac: LeEqU32> VisitRates<FixedI32<Frac>> {
    pub(crate) const BITS: [i32; VISIT_RATE_TABLE_LEN] = visit_rate_bits(Frac::U32);
}

/// `num / den` from the table when it is a tabulated visit rate (`num` = C,
/// `den - C` below the table's length), else `None`.
#[inline(always)]
pub(crate) fn tabulated_ratio_i32<Frac: LeEqU32>(num: u16, den: u32) -> Option<i32> {
    if num != VISIT_HALF_LIFE {
        return None;
    }
    let n = usize::try_from(den.checked_sub(u32::from(num))?).ok()?;
    VisitRates::<FixedI32<Frac>>::BITS.get(n).copied()
}

/// The 16-bit formats (host-side references only) always divide. (Generic
/// like the 32-bit one, so the macro calls both alike.)
#[inline(always)]
#[allow(clippy::extra_unused_type_parameters)]
pub(crate) fn tabulated_ratio_i16<Frac: LeEqU16>(_num: u16, _den: u32) -> Option<i16> {
    None
}

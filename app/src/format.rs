//! Number formatting for read-outs.

/// A value with a fixed number of significant digits, or "—" when not finite; below 10⁻⁴ and
/// from 10⁶ up as m×10ⁿ (4.23×10⁻¹⁰, not 0.000000000423: a person counts no zeros).
pub fn sig(value: f64, digits: usize) -> String {
    if !value.is_finite() {
        return "—".into();
    }
    if value == 0.0 {
        return "0".into();
    }
    let mag = value.abs().log10().floor() as i32;
    if !(-4..6).contains(&mag) {
        let m = value / 10f64.powi(mag);
        // Rounding may carry the mantissa to 10 (9.999 → 10.0).
        let (m, mag) = if m.abs() >= 10.0 - 0.5 * 10f64.powi(1 - digits as i32) {
            (m / 10.0, mag + 1)
        } else {
            (m, mag)
        };
        let decimals = digits.saturating_sub(1);
        return format!("{m:.decimals$}×10{}", superscript(mag));
    }
    let decimals = (digits as i32 - 1 - mag).max(0) as usize;
    format!("{value:.decimals$}")
}

/// An integer in superscript digits (−10 → ⁻¹⁰).
fn superscript(n: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut out = String::new();
    if n < 0 {
        out.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        out.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    out
}

/// As [`sig`] for a quantity known to `resolution` (its smallest meaningful step, in its
/// unit): a value smaller than half of it is 0 (rounding noise such as 7e-17 mm of a tip at
/// rest is not a position), and no more decimals than the resolution has are shown.
pub fn sig_at(value: f64, digits: usize, resolution: f64) -> String {
    if !value.is_finite() {
        return "—".into();
    }
    if value.abs() < 0.5 * resolution {
        return "0".into();
    }
    let mag = value.abs().log10().floor() as i32;
    let wanted = (digits as i32 - 1 - mag).max(0);
    let allowed = (-resolution.log10().floor() as i32).max(0);
    let decimals = wanted.min(allowed) as usize;
    format!("{value:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::{sig, sig_at};

    #[test]
    fn noise_below_the_resolution_is_zero() {
        assert_eq!(sig_at(7.0e-17, 3, 1e-4), "0");
        assert_eq!(sig_at(-1.13e-16, 3, 1e-4), "0");
        assert_eq!(sig_at(12.3456, 3, 1e-4), "12.3");
        assert_eq!(sig_at(0.000_123_4, 3, 1e-4), "0.0001");
        assert_eq!(sig_at(-0.0123, 3, 1e-4), "-0.0123");
        assert_eq!(sig_at(f64::NAN, 3, 1e-4), "—");
    }

    #[test]
    fn tiny_and_huge_values_are_written_with_a_power_of_ten() {
        assert_eq!(sig(4.23e-10, 3), "4.23×10⁻¹⁰");
        assert_eq!(sig(-9.999e-5, 2), "-1.0×10⁻⁴");
        assert_eq!(sig(1.2345e8, 4), "1.234×10⁸");
        assert_eq!(sig(0.000_123_4, 3), "0.000123");
        assert_eq!(sig(999_999.0, 3), "999999");
        assert_eq!(sig(2.5e6, 2), "2.5×10⁶");
    }

    #[test]
    fn significant_digits() {
        assert_eq!(sig(2.079_834, 4), "2.080");
        assert_eq!(sig(16.2345, 4), "16.23");
        assert_eq!(sig(1234.6, 3), "1235");
        assert_eq!(sig(f64::NAN, 3), "—");
    }
}

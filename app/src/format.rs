//! Number formatting for read-outs.

/// A value with a fixed number of significant digits, or "—" when not finite.
pub fn sig(value: f64, digits: usize) -> String {
    if !value.is_finite() {
        return "—".into();
    }
    if value == 0.0 {
        return "0".into();
    }
    let mag = value.abs().log10().floor() as i32;
    let decimals = (digits as i32 - 1 - mag).max(0) as usize;
    format!("{value:.decimals$}")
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
    fn significant_digits() {
        assert_eq!(sig(2.079_834, 4), "2.080");
        assert_eq!(sig(16.2345, 4), "16.23");
        assert_eq!(sig(1234.6, 3), "1235");
        assert_eq!(sig(f64::NAN, 3), "—");
    }
}

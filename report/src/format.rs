//! How numbers are shown to a reader: the one rounding of report.md and of
//! every plot label. A leaf module: it knows no report, plot or row.
//!
//! Rounding: 4 significant digits ([`sig4`]); summary.csv keeps full
//! precision (ARCHITECTURE.md, "Statistics").

/// A number with 4 significant digits: fixed notation for 1e-3 ≤ |x| < 1e6,
/// scientific otherwise; NaN is "—" and infinities "∞"/"-∞". The one
/// rounding used everywhere in report.md.
pub fn sig4(x: f64) -> String {
    if x.is_nan() {
        return "—".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "∞".into() } else { "-∞".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{x:.3e}");
    }
    // Round first, so that 9.9996 becomes 10.00 and not 10.000.
    let mag = a.log10().floor() as i32;
    let rounded = {
        let scale = 10f64.powi(3 - mag);
        (x * scale).round() / scale
    };
    let mag = rounded.abs().log10().floor() as i32;
    let decimals = (3 - mag).max(0) as usize;
    format!("{rounded:.decimals$}")
}

/// A fraction as a percentage with 4 significant digits.
pub fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{}%", sig4(100.0 * x))
    } else {
        sig4(x)
    }
}

/// An axis value as a label: integers without decimals; a value that has
/// at most 4 significant digits as written (0.3, 2.5) in its shortest form
/// (within sig4's fixed-notation range); else 4 significant digits.
pub fn axis_label(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        return format!("{v}");
    }
    let short = format!("{v}");
    let digits = short.trim_start_matches(['-', '0', '.']).chars().filter(char::is_ascii_digit).count();
    if (1e-3..1e6).contains(&v.abs()) && digits <= 4 {
        short
    } else {
        sig4(v)
    }
}

/// A point as the thesis writes it: (-4, 0); non-integers with 4 significant digits.
pub fn point(x: f64, y: f64) -> String {
    format!("({}, {})", axis_label(x), axis_label(y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig4_rounds_to_four_significant_digits() {
        assert_eq!(sig4(576.0), "576.0");
        assert_eq!(sig4(1234.56), "1235");
        assert_eq!(sig4(0.0390625), "0.03906");
        assert_eq!(sig4(9.99961), "10.00");
        assert_eq!(sig4(-3.14159), "-3.142");
        assert_eq!(sig4(123456.0), "123500");
        assert_eq!(sig4(2.5e-5), "2.500e-5");
        assert_eq!(sig4(f64::NAN), "—");
        assert_eq!(sig4(0.0), "0");
        assert_eq!(pct(0.2345), "23.45%");
    }

    #[test]
    fn points_show_integers_without_decimals() {
        assert_eq!(point(-4.0, 0.0), "(-4, 0)");
        assert_eq!(point(0.12345, 2.5), "(0.1235, 2.5)");
        assert_eq!(axis_label(0.3), "0.3");
        assert_eq!(axis_label(-0.0625), "-0.0625");
        assert_eq!(axis_label(1.0 / 3.0), "0.3333");
        assert_eq!(axis_label(1e-7), "1.000e-7");
    }
}

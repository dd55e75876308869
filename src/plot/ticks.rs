//! Number formatting for tick labels and annotations.

/// Decimals that show ticks of a 1-2-5 sequence spanning `lo..hi` with about `count` labels.
pub(crate) fn tick_decimals(lo: f64, hi: f64, count: usize) -> usize {
    let span = (hi - lo).abs();
    if !(span.is_finite() && span > 0.0) || count == 0 {
        return 1;
    }
    let raw = span / count as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude);
    (-step.log10().floor()).max(0.0) as usize
}

/// `v` with `decimals` digits, more if needed to show it exactly (e.g. 0.25), never "-0".
pub(crate) fn format_tick(v: f64, decimals: usize) -> String {
    let mut d = decimals.min(6);
    let mut s = format!("{v:.d$}");
    while d < 6 && (s.parse::<f64>().unwrap_or(v) - v).abs() > 1e-9 * v.abs().max(1.0) {
        d += 1;
        s = format!("{v:.d$}");
    }
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s.remove(0);
    }
    s
}

/// `v` compactly: integers from 10 up, else two significant digits (values printed on bars).
pub(crate) fn format_value(v: f64) -> String {
    if !v.is_finite() {
        return "–".to_string();
    }
    let a = v.abs();
    let decimals = if a >= 10.0 || a == 0.0 {
        0
    } else if a >= 1.0 {
        1
    } else {
        (1.0 - a.log10().floor()).clamp(0.0, 6.0) as usize
    };
    // Rounded, unlike ticks: a bar of 66.666… % reads "67", not "66.666667".
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// Powers of ten as "1e-3", other values in plain notation (log-axis labels).
pub(crate) fn format_log_tick(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let e = v.log10();
    if (e - e.round()).abs() < 1e-9 {
        let e = e.round() as i32;
        if (-2..=3).contains(&e) {
            format_tick(v, (-e).max(0) as usize)
        } else {
            format!("1e{e}")
        }
    } else {
        let m = v / 10f64.powf(e.floor());
        if (1e-3..1e4).contains(&v) {
            format_value(v)
        } else {
            format!("{}e{}", format_value(m), e.floor() as i32)
        }
    }
}

/// Smallest of 1, 2, 2.5, 5 × 10^k that is ≥ `v` (positive `v`); grid steps.
pub(crate) fn nice_step(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return 1.0;
    }
    let magnitude = 10f64.powf(v.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= v * (1.0 - 1e-12))
        .unwrap_or(10.0 * magnitude)
}

/// Smallest 1-2-5 number ≥ `v` (positive `v`); axis maxima.
pub(crate) fn nice_ceiling(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return 1.0;
    }
    let magnitude = 10f64.powf(v.log10().floor());
    [1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= v * (1.0 - 1e-12))
        .unwrap_or(10.0 * magnitude)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bar_values_are_rounded_to_two_significant_digits() {
        assert_eq!(format_value(66.666_666_7), "67");
        assert_eq!(format_value(8.333_333), "8.3");
        assert_eq!(format_value(0.123_456), "0.12");
        assert_eq!(format_value(-0.000_4), "-0.00040");
        assert_eq!(format_value(100.0), "100");
        assert_eq!(format_value(f64::NAN), "–");
    }
}

//! Numbers in messages ([`short`]).

/// `x` as a message shows it: the shortest digits that read back as `x`, in exponent form when
/// very large or very small (`1e308`, not a 309-digit number; `1e-9`), plain otherwise (`0.04`,
/// `12.5`, `-90`).
pub fn short(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn extremes_are_short_and_read_back() {
        for (x, s) in [
            (1e308, "1e308"),
            (-1e308, "-1e308"),
            (1e-9, "1e-9"),
            (2.5e-300, "2.5e-300"),
            (0.04, "0.04"),
            (12.5, "12.5"),
            (-90.0, "-90"),
            (0.0, "0"),
            (123456789012345.0, "123456789012345"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(short(x), s);
            if x.is_finite() {
                assert_eq!(s.parse::<f64>().unwrap(), x);
            }
        }
        assert_eq!(short(f64::NAN), "NaN");
    }
}

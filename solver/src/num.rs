//! Numbers in messages: ordinary magnitudes as Rust prints them (`0.007`, `1089.4`), very large
//! or very small ones in exponent form (`1e300`, `5e-324`), so that a message never spells out
//! hundreds of digits.

use std::fmt;

/// Magnitudes printed positionally: `LOW <= |x| < HIGH` (and 0); the others in exponent form.
const LOW: f64 = 1e-4;
const HIGH: f64 = 1e9;

/// A number shown compactly ([module docs](self)); a precision applies to either form
/// (`{:.3}` of 0.5 is `0.500`, of 1e300 `1.000e300`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compact(pub f64);

/// [`Compact`] of `x`.
pub fn num(x: f64) -> Compact {
    Compact(x)
}

impl fmt::Display for Compact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let ordinary = x == 0.0 || !x.is_finite() || (LOW..HIGH).contains(&x.abs());
        match (ordinary, f.precision()) {
            (true, None) => write!(f, "{x}"),
            (true, Some(p)) => write!(f, "{x:.p$}"),
            (false, None) => write!(f, "{x:e}"),
            (false, Some(p)) => write!(f, "{x:.p$e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordinary_numbers_positionally_the_others_with_an_exponent() {
        for (x, shown) in [
            (0.0, "0"),
            (0.007, "0.007"),
            (5e-4, "0.0005"),
            (1089.4, "1089.4"),
            (-0.5, "-0.5"),
            (1e-9, "1e-9"),
            (5e-324, "5e-324"),
            (1e300, "1e300"),
            (-1.7e9, "-1.7e9"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(num(x).to_string(), shown);
        }
        assert_eq!(format!("{:.3}", num(0.5)), "0.500");
        assert_eq!(format!("{:.3}", num(1e300)), "1.000e300");
        assert!(num(f64::MAX).to_string().len() < 30);
        assert!(num(f64::MIN_POSITIVE).to_string().len() < 30);
    }
}

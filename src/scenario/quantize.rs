//! Rounding of generated numbers, so written files read `0.074`, not `0.07391826…`, and a
//! re-read scene holds exactly the values the generator checked.

/// Object sizes: whole millimetres.
pub fn quantize_size(v: f64) -> f64 {
    (v * 1e3).round() / 1e3
}

/// Positions: tenths of a millimetre.
pub fn quantize_length(v: f64) -> f64 {
    let r = (v * 1e4).round() / 1e4;
    if r == 0.0 { 0.0 } else { r }
}

/// Yaw angles: thousandths of a radian in `(-π, π]`.
pub fn quantize_angle(v: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let wrapped = v - TAU * ((v + PI) / TAU).floor();
    let r = (wrapped * 1e3).round() / 1e3;
    if r == 0.0 { 0.0 } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_is_to_the_documented_steps() {
        assert_eq!(quantize_size(0.07391), 0.074);
        assert_eq!(quantize_length(0.652_349), 0.6523);
        assert_eq!(quantize_length(-0.000_01), 0.0);
        assert_eq!(quantize_angle(0.0004), 0.0);
        let a = quantize_angle(7.0);
        assert!((a - (7.0 - std::f64::consts::TAU)).abs() < 1e-3);
        assert!(a > -std::f64::consts::PI && a <= std::f64::consts::PI);
    }
}

//! Small numerical searches shared across modules (no solver needed).

/// Golden-section search for a minimum of `f` on `[a, b]` (unimodal there), `iterations`
/// shrinkings of the bracket by 0.618 each. Returns the better of the last two interior points
/// and its value, `(x, f(x))`. Kiefer (1953).
pub(crate) fn golden_section_min(
    f: impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    iterations: usize,
) -> (f64, f64) {
    let (mut a, mut b) = (a, b);
    let inv_phi = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = b - inv_phi * (b - a);
    let mut x2 = a + inv_phi * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..iterations {
        if f1 < f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - inv_phi * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + inv_phi * (b - a);
            f2 = f(x2);
        }
    }
    if f1 < f2 { (x1, f1) } else { (x2, f2) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_parabola_minimum() {
        let (x, v) = golden_section_min(|x| (x - 0.3).powi(2) + 2.0, -1.0, 4.0, 80);
        assert!((x - 0.3).abs() < 1e-7 && (v - 2.0).abs() < 1e-12, "{x} {v}");
    }
}

//! The classical fourth-order Runge-Kutta step that every plant integrates with.

/// One RK4 step of length `h` of `x' = f(x)` (the control input held inside `f`):
/// `x + h/6 (k1 + 2 k2 + 2 k3 + k4)`.
pub fn rk4<const N: usize>(x: &[f64; N], h: f64, f: impl Fn(&[f64; N]) -> [f64; N]) -> [f64; N] {
    let add = |a: &[f64; N], k: &[f64; N], s: f64| -> [f64; N] {
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = a[i] + s * k[i];
        }
        out
    };
    let k1 = f(x);
    let k2 = f(&add(x, &k1, h / 2.0));
    let k3 = f(&add(x, &k2, h / 2.0));
    let k4 = f(&add(x, &k3, h));
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_exponential_growth_to_fourth_order() {
        // x' = x from 1 over one step h: RK4 gives the Taylor series of e^h to h^4.
        let h = 0.1;
        let x = rk4(&[1.0], h, |x| [x[0]]);
        let taylor = 1.0 + h + h * h / 2.0 + h * h * h / 6.0 + h * h * h * h / 24.0;
        assert!((x[0] - taylor).abs() < 1e-15, "{} vs {taylor}", x[0]);
        assert!((x[0] - libm::exp(h)).abs() < 1e-7);
    }
}

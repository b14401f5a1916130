//! Adaptive Gauss–Kronrod (7, 15) quadrature, used for the Sedov energy integral.

use crate::error::AnalysisError;

/// Kronrod abscissae on [−1, 1] (non-negative half, descending; the odd-indexed ones are
/// the 7-point Gauss nodes).
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
/// Kronrod weights matching [`XGK`].
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// 7-point Gauss weights for the nodes XGK[1], XGK[3], XGK[5], XGK[7].
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// One G7/K15 panel: (Kronrod estimate, |Kronrod − Gauss|).
fn panel(f: &mut impl FnMut(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let fc = f(c);
    let mut k = WGK[7] * fc;
    let mut g = WG[3] * fc;
    for j in 0..7 {
        let x = h * XGK[j];
        let s = f(c - x) + f(c + x);
        k += WGK[j] * s;
        if j % 2 == 1 {
            g += WG[j / 2] * s;
        }
    }
    (k * h, ((k - g) * h).abs())
}

/// Result of [`integrate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Quadrature {
    /// The integral estimate.
    pub value: f64,
    /// Sum of the panel error estimates |K15 − G7| (a conservative bound: the K15 value is
    /// typically far more accurate than this).
    pub error: f64,
}

/// Integrate `f` over [a, b] by global adaptive bisection of the panel with the largest
/// error until the summed error estimate is below `abs_tol + rel_tol·|I|`.
pub(crate) fn integrate(
    mut f: impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    abs_tol: f64,
    rel_tol: f64,
) -> Result<Quadrature, AnalysisError> {
    const MAX_PANELS: usize = 2000;
    let (v, e) = panel(&mut f, a, b);
    let mut panels = vec![(a, b, v, e)];
    loop {
        let value: f64 = panels.iter().map(|p| p.2).sum();
        let error: f64 = panels.iter().map(|p| p.3).sum();
        if error <= abs_tol + rel_tol * value.abs() {
            return Ok(Quadrature { value, error });
        }
        if panels.len() >= MAX_PANELS {
            return Err(AnalysisError::NoConvergence {
                what: "adaptive Gauss-Kronrod quadrature",
                iterations: panels.len(),
            });
        }
        let worst = panels
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.3.total_cmp(&y.1.3))
            .map(|(i, _)| i)
            .unwrap_or(0);
        let (pa, pb, _, _) = panels.swap_remove(worst);
        let m = 0.5 * (pa + pb);
        let (v1, e1) = panel(&mut f, pa, m);
        let (v2, e2) = panel(&mut f, m, pb);
        panels.push((pa, m, v1, e1));
        panels.push((m, pb, v2, e2));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_panel_is_exact_for_degree_22_and_gauss_for_degree_13() {
        // K15 integrates polynomials up to degree 3·7+1 = 22 exactly and G7 up to 13;
        // checking both against ∫₀¹ x^n dx = 1/(n+1) catches any typo in the constants.
        for n in 0..=22 {
            let (k, e) = panel(&mut |x: f64| x.powi(n), 0.0, 1.0);
            let exact = 1.0 / f64::from(n + 1);
            assert!((k - exact).abs() < 1e-15, "degree {n}: {k} vs {exact}");
            if n <= 13 {
                assert!(e < 1e-15, "Gauss part wrong at degree {n}: {e}");
            }
        }
    }

    #[test]
    fn adaptive_handles_a_sqrt_endpoint_singularity() {
        // ∫₀¹ sqrt(x) dx = 2/3: the derivative is singular at 0, so this needs refinement.
        let q = integrate(|x: f64| x.sqrt(), 0.0, 1.0, 1e-13, 0.0).unwrap();
        assert!((q.value - 2.0 / 3.0).abs() < 1e-12, "{q:?}");
    }
}

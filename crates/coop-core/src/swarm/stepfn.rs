//! The attraction-repulsion step functions g_a (eqs. 9-11) and g_f
//! (eqs. 12-14) of the distance error x = |e^i(t)| - d.
//!
//! The family: g(x) = c x with a gain c in the open interval (1/beta, 1),
//! by default its midpoint (1 + 1/beta) / 2, and for g_f the exact step
//! g_f(x) = x wherever |x| <= eta. Any such c meets the strict inequalities
//! 9, 11, 12 and 14 in exact arithmetic; [`StepFunction::new`] also checks them
//! in floating point over a sweep of errors, because a gain a rounding error
//! away from 1/beta or 1 breaks them after all (c x rounds to x or to x / beta).

use serde::{Deserialize, Serialize};

/// Which attraction-repulsion function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub enum StepKind {
    /// g_a (eqs. 9-11): asymptotic convergence (Lemma 1).
    #[serde(rename = "g_a")]
    Ga,
    /// g_f (eqs. 12-14): finite-time convergence (Lemma 2, Theorem 1).
    #[serde(rename = "g_f")]
    Gf,
}

impl StepKind {
    /// `"g_a"` or `"g_f"`.
    pub fn name(self) -> &'static str {
        match self {
            StepKind::Ga => "g_a",
            StepKind::Gf => "g_f",
        }
    }
}

/// Why a step function is not in the family or breaks eqs. 9-14.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StepFnError {
    /// beta is not a finite number > 1.
    #[error("beta must be a finite number > 1 (got {0})")]
    Beta(f64),
    /// eta is not a finite number > 0.
    #[error("eta must be a finite number > 0 (got {0})")]
    Eta(f64),
    /// The gain lies outside (1/beta, 1).
    #[error("gain must lie strictly between 1/beta = {lo} and 1 (got {gain})")]
    Gain {
        /// The gain.
        gain: f64,
        /// 1/beta.
        lo: f64,
    },
    /// The function, as computed, breaks one of the inequalities.
    #[error("{kind}({x}) = {g} breaks eq. {eq} (beta = {beta}, eta = {eta})")]
    Inequality {
        /// `g_a` or `g_f`.
        kind: &'static str,
        /// The error where it fails.
        x: f64,
        /// The step there.
        g: f64,
        /// The equation broken.
        eq: u8,
        /// beta.
        beta: f64,
        /// eta.
        eta: f64,
    },
}

/// g_a or g_f with its parameters, checked against eqs. 9-14.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepFunction {
    kind: StepKind,
    beta: f64,
    eta: f64,
    gain: f64,
}

impl StepFunction {
    /// The member of the family with these parameters (`gain` `None`: the
    /// midpoint of (1/beta, 1)). `eta` is only used by g_f but must be valid.
    pub fn new(
        kind: StepKind,
        beta: f64,
        eta: f64,
        gain: Option<f64>,
    ) -> Result<Self, StepFnError> {
        if !(beta.is_finite() && beta > 1.0) {
            return Err(StepFnError::Beta(beta));
        }
        if !(eta.is_finite() && eta > 0.0) {
            return Err(StepFnError::Eta(eta));
        }
        let lo = 1.0 / beta;
        let gain = gain.unwrap_or((1.0 + lo) / 2.0);
        if !(gain.is_finite() && gain > lo && gain < 1.0) {
            return Err(StepFnError::Gain { gain, lo });
        }
        let f = Self {
            kind,
            beta,
            eta,
            gain,
        };
        f.check()?;
        Ok(f)
    }

    /// Which function this is.
    pub fn kind(&self) -> StepKind {
        self.kind
    }

    /// beta.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// eta.
    pub fn eta(&self) -> f64 {
        self.eta
    }

    /// The gain c.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// The step g(x) for the distance error x = |e| - d.
    #[inline]
    pub fn apply(&self, x: f64) -> f64 {
        match self.kind {
            StepKind::Gf if x.abs() <= self.eta => x,
            _ => self.gain * x,
        }
    }

    /// Checks eqs. 9-11 (g_a) or 12-14 (g_f) over errors from 1e-9 to 1e9
    /// around zero and eta, in the floating point the simulation uses.
    pub fn check(&self) -> Result<(), StepFnError> {
        let mut xs = vec![0.0];
        let mut x = 1e-9;
        while x <= 1e9 {
            xs.extend([x, x * 2.0, x * 5.0]);
            x *= 10.0;
        }
        for k in [1.0 - 1e-12, 1.0, 1.0 + 1e-12, 1.5, 2.0] {
            xs.push(self.eta * k);
        }
        for x in xs.clone() {
            xs.push(-x);
        }
        for x in xs {
            self.check_at(x)?;
        }
        Ok(())
    }

    fn check_at(&self, x: f64) -> Result<(), StepFnError> {
        let g = self.apply(x);
        let b = self.beta;
        let (ok, eq) = match self.kind {
            StepKind::Ga => {
                if x > 0.0 {
                    (x / b < g && g < x, 9)
                } else if x == 0.0 {
                    (g == 0.0, 10)
                } else {
                    (x < g && g < x / b, 11)
                }
            }
            StepKind::Gf => {
                if x > self.eta {
                    (x / b < g && g < x, 12)
                } else if x >= -self.eta {
                    (g == x, 13)
                } else {
                    (x < g && g < x / b, 14)
                }
            }
        };
        if ok {
            Ok(())
        } else {
            Err(StepFnError::Inequality {
                kind: self.kind.name(),
                x,
                g,
                eq,
                beta: b,
                eta: self.eta,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_meet_the_inequalities() {
        for beta in [1.0001, 1.5, 2.0, 10.0, 1e6] {
            for eta in [1e-6, 0.5, 100.0] {
                for kind in [StepKind::Ga, StepKind::Gf] {
                    let f = StepFunction::new(kind, beta, eta, None).unwrap();
                    assert!(f.gain() > 1.0 / beta && f.gain() < 1.0);
                }
            }
        }
    }

    #[test]
    fn g_f_is_exact_inside_eta_and_g_a_never_is() {
        let gf = StepFunction::new(StepKind::Gf, 2.0, 0.5, None).unwrap();
        let ga = StepFunction::new(StepKind::Ga, 2.0, 0.5, None).unwrap();
        assert_eq!(gf.apply(0.3), 0.3);
        assert_eq!(gf.apply(-0.5), -0.5);
        assert_eq!(gf.apply(2.0), 1.5);
        assert_eq!(ga.apply(0.3), 0.3 * 0.75);
        assert_eq!(ga.apply(0.0), 0.0);
        assert_eq!(ga.apply(-2.0), -1.5);
    }

    #[test]
    fn bad_parameters_are_named() {
        let k = StepKind::Gf;
        assert_eq!(
            StepFunction::new(k, 1.0, 0.5, None),
            Err(StepFnError::Beta(1.0))
        );
        assert!(matches!(
            StepFunction::new(k, f64::NAN, 0.5, None),
            Err(StepFnError::Beta(_))
        ));
        assert_eq!(
            StepFunction::new(k, 2.0, 0.0, None),
            Err(StepFnError::Eta(0.0))
        );
        assert!(matches!(
            StepFunction::new(k, 2.0, 0.5, Some(0.5)),
            Err(StepFnError::Gain { .. })
        ));
        assert!(matches!(
            StepFunction::new(k, 2.0, 0.5, Some(1.0)),
            Err(StepFnError::Gain { .. })
        ));
    }

    #[test]
    fn a_gain_that_rounds_onto_a_bound_breaks_an_inequality() {
        // The float just above 1/3 is a valid gain in exact arithmetic, but
        // c x rounds to the same float as x / 3 for some x.
        let g = f64::from_bits((1.0f64 / 3.0).to_bits() + 1);
        assert!(g > 1.0 / 3.0);
        let e = StepFunction::new(StepKind::Gf, 3.0, 0.5, Some(g)).unwrap_err();
        assert!(
            matches!(e, StepFnError::Inequality { eq: 12 | 14, .. }),
            "{e}"
        );
        let e = StepFunction::new(StepKind::Ga, 3.0, 0.5, Some(g)).unwrap_err();
        assert!(
            matches!(e, StepFnError::Inequality { eq: 9 | 11, .. }),
            "{e}"
        );
    }
}

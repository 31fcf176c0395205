//! Parameters of the shunting equation (7); defaults are the paper's simulation values.

use crate::error::{check_range, Error, Result};

/// Parameters of the neural field, equation (7) of Li & Yang (2024).
///
/// `beta = 0` gives plain BINN, equation (2). Weights are `w = mu / |kl|` over the
/// eight neighbours (r0 = sqrt 2) and `v = beta * w`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldParams {
    /// Passive decay rate A (1/s).
    pub a: f64,
    /// Upper bound B of the activity.
    pub b: f64,
    /// Lower bound D (activity stays in [-D, B]).
    pub d: f64,
    /// Lateral weight constant mu.
    pub mu: f64,
    /// External input magnitude E.
    pub e: f64,
    /// Threshold sigma of the inhibitory lateral connections (must be <= 0).
    pub sigma: f64,
    /// Inhibitory-to-excitatory weight ratio beta in [0, 1].
    pub beta: f64,
    /// Ours, off in the paper: a diagonal neighbour across a blocked corner (either
    /// orthogonal cell between the two an obstacle) is not connected, as a robot may
    /// not step there. With it the field's connections are the robot's moves, so
    /// activity cannot leak through a diagonal pinhole into a place the robot cannot
    /// reach that way (a true local maximum of the climb).
    pub seal_corners: bool,
}

impl Default for FieldParams {
    fn default() -> Self {
        Self {
            a: 5.0,
            b: 1.0,
            d: 1.0,
            mu: 1.0,
            e: 70.0,
            sigma: -0.5,
            beta: 0.0,
            seal_corners: false,
        }
    }
}

impl FieldParams {
    /// Plain BINN (beta = 0) with the paper's values.
    pub fn binn() -> Self {
        Self::default()
    }

    /// Checks every value once; the kernels then assume valid input.
    pub fn validate(&self) -> Result<()> {
        check_range("A", self.a, 1e-9, 1e6)?;
        check_range("B", self.b, 1e-9, 1e6)?;
        check_range("D", self.d, 1e-9, 1e6)?;
        check_range("mu", self.mu, 0.0, 1e6)?;
        // E = 0 gives targets no pull and obstacles no push: nothing a robot could climb
        check_range("E", self.e, 1e-9, 1e9)?;
        check_range("beta", self.beta, 0.0, 1.0)?;
        check_range("sigma", self.sigma, -1e6, 1e6)?;
        if self.sigma > 0.0 {
            return Err(Error::InvalidParameter {
                name: "sigma",
                value: self.sigma,
                reason: "must be <= 0: a positive threshold makes every weakly active neuron inhibit its neighbours"
                    .into(),
            });
        }
        if self.mu == 0.0 {
            return Err(Error::InvalidParameter {
                name: "mu",
                value: self.mu,
                reason: "must be positive: with no lateral weight activity cannot spread".into(),
            });
        }
        Ok(())
    }

    /// Lateral gain of a free neuron with eight free neighbours, 4 mu + 4 mu / sqrt 2.
    pub fn lateral_gain(&self) -> f64 {
        self.mu * (4.0 + 4.0 * std::f64::consts::FRAC_1_SQRT_2)
    }

    /// Whether free space decays to zero far from a target (A >= lateral gain * B);
    /// otherwise it settles on a plateau near `1 - A / (gain B)`.
    pub fn decays(&self) -> bool {
        self.a >= self.lateral_gain() * self.b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_named() {
        FieldParams::default().validate().unwrap();
        let p = FieldParams {
            a: f64::NAN,
            ..Default::default()
        };
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("A = NaN"), "{e}");
        let p = FieldParams {
            beta: 2.0,
            ..Default::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("beta"));
        let p = FieldParams {
            sigma: 0.5,
            ..Default::default()
        };
        assert!(p.validate().is_err());
    }
}
